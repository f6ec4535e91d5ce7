/*
 * Pipeline recipes: the gst-launch text of the network pipelines, kept once
 * in pipelines/NAME.pipeline and expanded by wfplay (the shell scripts) and by
 * wfnetlab (the network lab) alike.
 *
 * A recipe file is gst-launch-1.0 text with named placeholders:
 *   ${name}       the value of variable name
 *   ${name+N}     an integer variable plus N (also ${name-N}), e.g. ports
 *   # ...         a comment line
 *   @default name=value
 *                 the value of name unless the caller set one (the
 *                 recipe's settings live in these lines)
 *   @session ELEMENT INDEX PROP=VALUE ...
 *                 after parsing: set PROP on the internal RTPSession of
 *                 session INDEX of the rtpbin named ELEMENT (properties
 *                 gst-launch cannot reach); nothing when no PROP is left
 *                 after expansion
 * Every other line is pipeline text; the lines are joined with spaces.
 * A placeholder without a value is an error, so is a directive that does
 * not parse.
 */
#ifndef WF_TOOLS_RECIPE_H
#define WF_TOOLS_RECIPE_H

#include <gst/gst.h>

G_BEGIN_DECLS

typedef struct Recipe Recipe;

Recipe *recipe_new (void);
void recipe_free (Recipe *r);

/* Sets a variable (before the files that use it are added); a later set
 * replaces an earlier one. */
void recipe_set (Recipe *r, const gchar *name, const gchar *value);
void recipe_setf (Recipe *r, const gchar *name, const gchar *fmt, ...)
    G_GNUC_PRINTF (3, 4);
/* "name=value", as given on a command line; FALSE without '='. */
gboolean recipe_set_assignment (Recipe *r, const gchar *assignment,
    GError **err);

/* The file of a recipe by name ("sender" -> DIR/sender.pipeline), DIR the
 * environment's WF_RECIPE_DIR, else the source tree's pipelines/ while it
 * holds the file, else the installed share/gst-wireframe/pipelines. A name
 * with a '/' or ending in .pipeline is taken as a path as it is. */
gchar *recipe_path (const gchar *name);

/* Expands a recipe file (by name or path, as recipe_path) and appends its
 * text and directives. */
gboolean recipe_add (Recipe *r, const gchar *name, GError **err);
/* Appends pipeline text as it is (no placeholders). */
void recipe_add_text (Recipe *r, const gchar *text);
/* Appends the words of a command line (NULL-terminated) as
 * gst_parse_launchv() takes them: spaces outside quotes are escaped, so a
 * word stays one word. */
void recipe_add_argv (Recipe *r, gchar **argv);

/* The pipeline text so far. */
const gchar *recipe_text (const Recipe *r);

/* Parses the text (fatal errors are errors) and applies the directives. */
GstElement *recipe_launch (Recipe *r, GError **err);

G_END_DECLS

#endif
