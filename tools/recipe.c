/* Pipeline recipes (recipe.h). */
#include "recipe.h"

#include <stdlib.h>
#include <string.h>

#ifndef WF_RECIPE_DIR
#define WF_RECIPE_DIR "pipelines"
#endif
#ifndef WF_RECIPE_INSTALL_DIR
#define WF_RECIPE_INSTALL_DIR WF_RECIPE_DIR
#endif

struct Recipe {
  GHashTable *vars; /* name -> value */
  GString *text;
  GPtrArray *sessions; /* expanded @session lines */
};

#define RECIPE_ERROR (g_quark_from_static_string("recipe-error"))

Recipe *recipe_new(void)
{
  Recipe *r = g_new0(Recipe, 1);

  r->vars = g_hash_table_new_full(g_str_hash, g_str_equal, g_free, g_free);
  r->text = g_string_new(NULL);
  r->sessions = g_ptr_array_new_with_free_func(g_free);
  return r;
}

void recipe_free(Recipe *r)
{
  if (!r)
    return;
  g_hash_table_unref(r->vars);
  g_string_free(r->text, TRUE);
  g_ptr_array_unref(r->sessions);
  g_free(r);
}

void recipe_set(Recipe *r, const gchar *name, const gchar *value)
{
  g_hash_table_replace(r->vars, g_strdup(name), g_strdup(value));
}

void recipe_setf(Recipe *r, const gchar *name, const gchar *fmt, ...)
{
  va_list ap;

  va_start(ap, fmt);
  g_hash_table_replace(r->vars, g_strdup(name), g_strdup_vprintf(fmt, ap));
  va_end(ap);
}

gboolean recipe_set_assignment(Recipe *r, const gchar *assignment, GError **err)
{
  const gchar *eq = strchr(assignment, '=');
  gchar *name;

  if (!eq || eq == assignment) {
    g_set_error(err, RECIPE_ERROR, 1, "\"%s\" is not NAME=VALUE", assignment);
    return FALSE;
  }
  name = g_strndup(assignment, (gsize)(eq - assignment));
  recipe_set(r, name, eq + 1);
  g_free(name);
  return TRUE;
}

gchar *recipe_path(const gchar *name)
{
  const gchar *dir = g_getenv("WF_RECIPE_DIR");
  gchar *path;

  if (strchr(name, '/') || g_str_has_suffix(name, ".pipeline"))
    return g_strdup(name);
  if (dir && *dir)
    return g_strdup_printf("%s/%s.pipeline", dir, name);
  /* the source tree's while it is there (a build), else the installed */
  path = g_strdup_printf("%s/%s.pipeline", WF_RECIPE_DIR, name);
  if (!g_file_test(path, G_FILE_TEST_EXISTS)) {
    g_free(path);
    path = g_strdup_printf("%s/%s.pipeline", WF_RECIPE_INSTALL_DIR, name);
  }
  return path;
}

/* Expands the placeholders of one line into out. */
static gboolean expand(Recipe *r, const gchar *line, GString *out, const gchar *where,
                       GError **err)
{
  const gchar *p = line;

  while (*p) {
    const gchar *start = strstr(p, "${"), *end;
    gchar *ref, *op;
    const gchar *value;
    gint64 delta = 0;

    if (!start) {
      g_string_append(out, p);
      break;
    }
    g_string_append_len(out, p, start - p);
    end = strchr(start + 2, '}');
    if (!end) {
      g_set_error(err, RECIPE_ERROR, 2, "%s: \"${\" without \"}\"", where);
      return FALSE;
    }
    ref = g_strndup(start + 2, (gsize)(end - start - 2));
    op = strpbrk(ref, "+-");
    if (op) {
      gchar *rest;

      delta = g_ascii_strtoll(op + 1, &rest, 10);
      if (op[1] == '\0' || *rest) {
        g_set_error(err, RECIPE_ERROR, 3, "%s: bad offset in ${%s}", where, ref);
        g_free(ref);
        return FALSE;
      }
      if (*op == '-')
        delta = -delta;
      *op = '\0';
    }
    value = g_hash_table_lookup(r->vars, ref);
    if (!value) {
      g_set_error(err, RECIPE_ERROR, 4, "%s: no value for ${%s}", where, ref);
      g_free(ref);
      return FALSE;
    }
    if (op) {
      gchar *rest;
      gint64 v = g_ascii_strtoll(value, &rest, 10);

      if (!*value || *rest) {
        g_set_error(err, RECIPE_ERROR, 5,
                    "%s: ${%s} is \"%s\", not a "
                    "number",
                    where, ref, value);
        g_free(ref);
        return FALSE;
      }
      g_string_append_printf(out, "%" G_GINT64_FORMAT, v + delta);
    } else {
      g_string_append(out, value);
    }
    g_free(ref);
    p = end + 1;
  }
  return TRUE;
}

gboolean recipe_add(Recipe *r, const gchar *name, GError **err)
{
  gchar *path = recipe_path(name), *contents = NULL, **lines;
  gboolean ok = TRUE;

  if (!g_file_get_contents(path, &contents, NULL, err)) {
    g_free(path);
    return FALSE;
  }
  lines = g_strsplit(contents, "\n", -1);
  g_free(contents);
  /* the defaults first: they may come after the lines that use them */
  for (guint i = 0; lines[i] && ok; i++) {
    const gchar *l = lines[i] + strspn(lines[i], " \t");

    if (g_str_has_prefix(l, "@default ")) {
      const gchar *a = l + 9 + strspn(l + 9, " \t");
      const gchar *eq = strchr(a, '=');
      gchar *var;

      if (!eq || eq == a) {
        g_set_error(err, RECIPE_ERROR, 6, "%s:%u: @default NAME=VALUE", path, i + 1);
        ok = FALSE;
        break;
      }
      var = g_strndup(a, (gsize)(eq - a));
      if (!g_hash_table_contains(r->vars, var))
        recipe_set(r, var, eq + 1);
      g_free(var);
    }
  }
  for (guint i = 0; lines[i] && ok; i++) {
    const gchar *l = lines[i] + strspn(lines[i], " \t");
    gchar *where = g_strdup_printf("%s:%u", path, i + 1);
    GString *x = g_string_new(NULL);

    if (*l == '\0' || *l == '#' || g_str_has_prefix(l, "@default ")) {
      /* nothing */
    } else if (g_str_has_prefix(l, "@session ")) {
      ok = expand(r, l + 9, x, where, err);
      if (ok)
        g_ptr_array_add(r->sessions, g_strdup_printf("%s\t%s", where, x->str));
    } else if (*l == '@') {
      g_set_error(err, RECIPE_ERROR, 7, "%s: unknown directive", where);
      ok = FALSE;
    } else {
      ok = expand(r, l, x, where, err);
      if (ok) {
        if (r->text->len)
          g_string_append_c(r->text, ' ');
        g_string_append(r->text, x->str);
      }
    }
    g_string_free(x, TRUE);
    g_free(where);
  }
  g_strfreev(lines);
  g_free(path);
  return ok;
}

void recipe_add_text(Recipe *r, const gchar *text)
{
  if (r->text->len)
    g_string_append_c(r->text, ' ');
  g_string_append(r->text, text);
}

void recipe_add_argv(Recipe *r, gchar **argv)
{
  for (guint i = 0; argv[i]; i++) {
    gboolean quoted = FALSE;

    if (r->text->len)
      g_string_append_c(r->text, ' ');
    for (const gchar *c = argv[i]; *c; c++) {
      if (*c == '"' && (c == argv[i] || c[-1] != '\\'))
        quoted = !quoted;
      if (*c == ' ' && !quoted)
        g_string_append_c(r->text, '\\');
      g_string_append_c(r->text, *c);
    }
  }
}

const gchar *recipe_text(const Recipe *r)
{
  return r->text->str;
}

/* "@session ELEMENT INDEX PROP=VALUE ...": the properties of an rtpbin
 * session's RTPSession object. */
static gboolean apply_session(GstElement *pipeline, const gchar *line, GError **err)
{
  const gchar *tab = strchr(line, '\t');
  gchar *where = g_strndup(line, (gsize)(tab - line));
  gchar **tok = g_strsplit_set(tab + 1, " \t", -1);
  GstElement *rb = NULL;
  GObject *sess = NULL;
  gboolean ok = FALSE;
  guint n = 0;
  gchar *args[64];

  for (guint i = 0; tok[i]; i++)
    if (*tok[i] && n < G_N_ELEMENTS(args))
      args[n++] = tok[i];
  if (n < 2 || !g_ascii_isdigit(args[1][0])) {
    g_set_error(err, RECIPE_ERROR, 8,
                "%s: @session ELEMENT INDEX "
                "PROP=VALUE ...",
                where);
    goto done;
  }
  if (n == 2) {
    ok = TRUE;
    goto done;
  }
  rb = GST_IS_BIN(pipeline) ? gst_bin_get_by_name(GST_BIN(pipeline), args[0]) : NULL;
  if (rb && g_signal_lookup("get-internal-session", G_OBJECT_TYPE(rb)))
    g_signal_emit_by_name(rb, "get-internal-session", (guint)atoi(args[1]), &sess);
  if (!sess) {
    g_set_error(err, RECIPE_ERROR, 9,
                "%s: no rtpbin \"%s\" with a session "
                "%s",
                where, args[0], args[1]);
    goto done;
  }
  for (guint i = 2; i < n; i++) {
    gchar *eq = strchr(args[i], '=');

    if (!eq ||
        !g_object_class_find_property(G_OBJECT_GET_CLASS(sess), (*eq = '\0', args[i]))) {
      g_set_error(err, RECIPE_ERROR, 10,
                  "%s: RTPSession has no property "
                  "\"%s\"",
                  where, args[i]);
      goto done;
    }
    gst_util_set_object_arg(sess, args[i], eq + 1);
  }
  ok = TRUE;

done:
  if (sess)
    g_object_unref(sess);
  if (rb)
    gst_object_unref(rb);
  g_strfreev(tok);
  g_free(where);
  return ok;
}

GstElement *recipe_launch(Recipe *r, GError **err)
{
  GstElement *p = gst_parse_launch_full(r->text->str, NULL, GST_PARSE_FLAG_FATAL_ERRORS, err);

  if (!p)
    return NULL;
  for (guint i = 0; i < r->sessions->len; i++)
    if (!apply_session(p, g_ptr_array_index(r->sessions, i), err)) {
      gst_object_unref(p);
      return NULL;
    }
  return p;
}
