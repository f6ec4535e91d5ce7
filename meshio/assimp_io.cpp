// Scene files (glTF 2.0 .gltf/.glb, FBX, Collada) through assimp: the
// reference mesh (one node per mesh primitive and node instance) and its
// animation baked to per-frame vertex positions (morph targets, skinning and
// node transforms evaluated here; assimp only parses). Behind
// meshio_private.h; nothing here throws out of the C functions.
#include "meshio_private.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace {

const char *const kExts[] = {".gltf", ".glb", ".fbx", ".dae"};

bool scene_ext(const std::string &path)
{
  for (const char *e : kExts)
    if (wfio_has_ext(path.c_str(), e))
      return true;
  return false;
}

// "file.gltf#sel": the file and the animation selector (empty when none).
void split_selector(const char *spec, std::string &file, std::string &sel)
{
  std::string s(spec);
  size_t hash = s.rfind('#');
  if (hash != std::string::npos && scene_ext(s.substr(0, hash))) {
    file = s.substr(0, hash);
    sel = s.substr(hash + 1);
  } else {
    file = s;
    sel.clear();
  }
}

struct Instance {
  const aiNode *node;
  const aiMesh *mesh;
};

// A loaded file: the importer owns the scene.
struct Loaded {
  Assimp::Importer importer;
  const aiScene *scene = nullptr;
  std::vector<const aiNode *> order; // depth first, parents before children
  std::map<const aiNode *, size_t> index;
  std::vector<Instance> instances; // the wireframe nodes
  std::map<std::string, const aiNode *> by_name;
};

void walk(Loaded &l, const aiNode *n)
{
  l.index[n] = l.order.size();
  l.order.push_back(n);
  l.by_name.emplace(n->mName.C_Str(), n);
  for (unsigned i = 0; i < n->mNumMeshes; i++) {
    if (n->mMeshes[i] >= l.scene->mNumMeshes)
      continue;
    const aiMesh *m = l.scene->mMeshes[n->mMeshes[i]];
    if (m->mNumVertices > 0 &&
        (m->mPrimitiveTypes & (aiPrimitiveType_TRIANGLE | aiPrimitiveType_POLYGON)))
      l.instances.push_back({n, m});
  }
  for (unsigned i = 0; i < n->mNumChildren; i++)
    walk(l, n->mChildren[i]);
}

int load(const std::string &file, Loaded &l)
{
  std::FILE *f = std::fopen(file.c_str(), "rb");
  if (!f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", file.c_str(),
                     std::strerror(errno));
  std::fclose(f);
  // glTF is indexed already: keep its vertex order. FBX and Collada come out
  // of assimp with one vertex per face corner: join them on position only
  // (normals, UVs, colours removed first) to get the mesh's topology back.
  unsigned flags = aiProcess_ValidateDataStructure;
  if (!wfio_has_ext(file.c_str(), ".gltf") && !wfio_has_ext(file.c_str(), ".glb")) {
    l.importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                                  aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                      aiComponent_COLORS | aiComponent_TEXCOORDS);
    flags |= aiProcess_RemoveComponent | aiProcess_JoinIdenticalVertices;
  }
  l.scene = l.importer.ReadFile(file, flags);
  if (!l.scene || !l.scene->mRootNode)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %s", file.c_str(),
                     l.importer.GetErrorString());
  walk(l, l.scene->mRootNode);
  if (l.instances.empty())
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: no mesh with faces", file.c_str());
  return WF_OK;
}

double key_seconds(const aiAnimation *a, double ticks)
{
  double tps = a->mTicksPerSecond > 0 ? a->mTicksPerSecond : 1.0;
  return ticks / tps;
}

template <typename Key> size_t key_before(const Key *keys, unsigned n, double t)
{
  // last key with time <= t (0 when t is before the first); keys ascend
  const Key *it =
      std::upper_bound(keys, keys + n, t, [](double x, const Key &k) { return x < k.mTime; });
  return it == keys ? 0 : (size_t)(it - keys) - 1;
}

aiVector3D sample(const aiVectorKey *k, unsigned n, double t)
{
  size_t i = key_before(k, n, t);
  if (i + 1 >= n || t <= k[i].mTime)
    return k[i].mValue;
  double f = (t - k[i].mTime) / (k[i + 1].mTime - k[i].mTime);
  return k[i].mValue + (k[i + 1].mValue - k[i].mValue) * (ai_real)f;
}

aiQuaternion sample(const aiQuatKey *k, unsigned n, double t)
{
  size_t i = key_before(k, n, t);
  if (i + 1 >= n || t <= k[i].mTime)
    return k[i].mValue;
  double f = (t - k[i].mTime) / (k[i + 1].mTime - k[i].mTime);
  aiQuaternion q;
  aiQuaternion::Interpolate(q, k[i].mValue, k[i + 1].mValue, (ai_real)f);
  return q.Normalize();
}

// Weight of every anim mesh of a mesh at time t (ticks) from a morph channel.
void sample_weights(const aiMeshMorphAnim *ch, double t, std::vector<double> &w)
{
  if (ch->mNumKeys == 0)
    return;
  const aiMeshMorphKey *k = ch->mKeys;
  size_t i = key_before(k, ch->mNumKeys, t);
  double f = 0;
  if (i + 1 < ch->mNumKeys && t > k[i].mTime)
    f = (t - k[i].mTime) / (k[i + 1].mTime - k[i].mTime);
  std::fill(w.begin(), w.end(), 0.0);
  for (unsigned j = 0; j < k[i].mNumValuesAndWeights; j++)
    if (k[i].mValues[j] < w.size())
      w[k[i].mValues[j]] += (1 - f) * k[i].mWeights[j];
  if (f > 0)
    for (unsigned j = 0; j < k[i + 1].mNumValuesAndWeights; j++)
      if (k[i + 1].mValues[j] < w.size())
        w[k[i + 1].mValues[j]] += f * k[i + 1].mWeights[j];
}

} // namespace

// The evaluator behind a WfAnim of a scene file.
struct WfioSceneAnim {
  Loaded l;
  const aiAnimation *anim = nullptr;
  double t0 = 0, fps = 0; // seconds of frame 0, frames per second
  uint32_t frames = 1;
  uint32_t vertices = 0;
  std::vector<const aiNodeAnim *> node_chan;  // per order index
  std::vector<const aiMeshMorphAnim *> morph; // per instance
  std::vector<aiMatrix4x4> global;
  std::vector<double> weights;

  // Writes the positions at time t (seconds; anim may be null: the rest pose).
  void evaluate(double seconds, float *out)
  {
    double t = anim ? seconds * (anim->mTicksPerSecond > 0 ? anim->mTicksPerSecond : 1.0) : 0;
    global.resize(l.order.size());
    for (size_t i = 0; i < l.order.size(); i++) {
      const aiNode *n = l.order[i];
      aiMatrix4x4 local = n->mTransformation;
      const aiNodeAnim *c = i < node_chan.size() ? node_chan[i] : nullptr;
      if (c) {
        aiVector3D s(1, 1, 1), p(0, 0, 0);
        aiQuaternion r;
        n->mTransformation.Decompose(s, r, p);
        if (c->mNumPositionKeys)
          p = sample(c->mPositionKeys, c->mNumPositionKeys, t);
        if (c->mNumRotationKeys)
          r = sample(c->mRotationKeys, c->mNumRotationKeys, t);
        if (c->mNumScalingKeys)
          s = sample(c->mScalingKeys, c->mNumScalingKeys, t);
        local = aiMatrix4x4(s, r, p);
      }
      global[i] = n->mParent ? global[l.index[n->mParent]] * local : local;
    }
    size_t base = 0;
    std::vector<aiVector3D> pos, skinned;
    for (size_t i = 0; i < l.instances.size(); i++) {
      const aiMesh *m = l.instances[i].mesh;
      pos.assign(m->mVertices, m->mVertices + m->mNumVertices);
      if (m->mNumAnimMeshes) {
        weights.assign(m->mNumAnimMeshes, 0.0);
        for (unsigned a = 0; a < m->mNumAnimMeshes; a++)
          weights[a] = m->mAnimMeshes[a]->mWeight;
        if (i < morph.size() && morph[i])
          sample_weights(morph[i], t, weights);
        // anim meshes hold the target's positions: base + sum w (target - base)
        for (unsigned a = 0; a < m->mNumAnimMeshes; a++) {
          const aiAnimMesh *am = m->mAnimMeshes[a];
          if (!am->mVertices || am->mNumVertices != m->mNumVertices || weights[a] == 0)
            continue;
          for (unsigned v = 0; v < m->mNumVertices; v++)
            pos[v] += (am->mVertices[v] - m->mVertices[v]) * (ai_real)weights[a];
        }
      }
      if (m->mNumBones) {
        // world = sum_b w * joint global * inverse bind (the mesh node's own
        // transform does not apply to a skinned mesh, as glTF says)
        skinned.assign(m->mNumVertices, aiVector3D(0, 0, 0));
        std::vector<double> total(m->mNumVertices, 0.0);
        for (unsigned b = 0; b < m->mNumBones; b++) {
          const aiBone *bone = m->mBones[b];
          auto it = l.by_name.find(bone->mName.C_Str());
          if (it == l.by_name.end())
            continue;
          aiMatrix4x4 mat = global[l.index[it->second]] * bone->mOffsetMatrix;
          for (unsigned w = 0; w < bone->mNumWeights; w++) {
            unsigned v = bone->mWeights[w].mVertexId;
            if (v >= m->mNumVertices)
              continue;
            skinned[v] += (mat * pos[v]) * bone->mWeights[w].mWeight;
            total[v] += bone->mWeights[w].mWeight;
          }
        }
        // vertices no bone holds stay where the mesh node puts them
        const aiMatrix4x4 &g = global[l.index[l.instances[i].node]];
        for (unsigned v = 0; v < m->mNumVertices; v++)
          pos[v] = total[v] > 0 ? skinned[v] : g * pos[v];
      } else {
        const aiMatrix4x4 &g = global[l.index[l.instances[i].node]];
        for (auto &p : pos)
          p = g * p;
      }
      for (unsigned v = 0; v < m->mNumVertices; v++) {
        out[3 * (base + v) + 0] = (float)pos[v].x;
        out[3 * (base + v) + 1] = (float)pos[v].y;
        out[3 * (base + v) + 2] = (float)pos[v].z;
      }
      base += m->mNumVertices;
    }
  }
};

namespace {

int check_instances(const std::string &file, const Loaded &l, uint32_t *total)
{
  uint64_t nv = 0, ni = 0;
  for (const Instance &in : l.instances) {
    nv += in.mesh->mNumVertices;
    for (unsigned f = 0; f < in.mesh->mNumFaces; f++)
      ni += in.mesh->mFaces[f].mNumIndices;
  }
  if (l.instances.size() > WF_MAX_NODES || nv > WF_MAX_VERTICES || ni > WF_MAX_FACE_INDICES)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %zu meshes, %llu vertices: beyond the limits",
                     file.c_str(), l.instances.size(), (unsigned long long)nv);
  *total = (uint32_t)nv;
  return WF_OK;
}

// The frame rate of an animation: the smallest gap between its key times,
// snapped to a whole number of frames per second within 1e-3.
void frame_timing(const aiAnimation *a, double *t0, double *fps, uint32_t *frames)
{
  std::vector<double> t;
  for (unsigned c = 0; c < a->mNumChannels; c++) {
    const aiNodeAnim *n = a->mChannels[c];
    for (unsigned k = 0; k < n->mNumPositionKeys; k++)
      t.push_back(n->mPositionKeys[k].mTime);
    for (unsigned k = 0; k < n->mNumRotationKeys; k++)
      t.push_back(n->mRotationKeys[k].mTime);
    for (unsigned k = 0; k < n->mNumScalingKeys; k++)
      t.push_back(n->mScalingKeys[k].mTime);
  }
  for (unsigned c = 0; c < a->mNumMorphMeshChannels; c++)
    for (unsigned k = 0; k < a->mMorphMeshChannels[c]->mNumKeys; k++)
      t.push_back(a->mMorphMeshChannels[c]->mKeys[k].mTime);
  for (double &x : t)
    x = key_seconds(a, x);
  std::sort(t.begin(), t.end());
  *t0 = t.empty() ? 0 : t.front();
  *fps = 0;
  *frames = 1;
  double gap = 0;
  for (size_t i = 1; i < t.size(); i++)
    if (t[i] - t[i - 1] > 1e-6 && (gap == 0 || t[i] - t[i - 1] < gap))
      gap = t[i] - t[i - 1];
  if (gap <= 0)
    return;
  double f = 1.0 / gap;
  if (std::fabs(f - std::round(f)) < 1e-3 * f)
    f = std::round(f);
  f = std::min(f, 1000.0);
  double n = std::floor((t.back() - t.front()) * f + 0.5) + 1;
  *fps = f;
  *frames = (uint32_t)std::min(n, 1e6);
}

std::string animation_list(const aiScene *s)
{
  std::string out;
  for (unsigned i = 0; i < s->mNumAnimations; i++) {
    if (i)
      out += ", ";
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%u", i);
    out += buf;
    if (s->mAnimations[i]->mName.length) {
      out += " '";
      out += s->mAnimations[i]->mName.C_Str();
      out += "'";
    }
  }
  return out.empty() ? "none" : out;
}

} // namespace

extern "C" int wfio_scene_file(const char *path)
{
  std::string file, sel;
  split_selector(path, file, sel);
  return scene_ext(file) ? 1 : 0;
}

extern "C" int wfio_scene_read(const char *path, WfScene **out)
{
  *out = nullptr;
  try {
    std::string file, sel;
    split_selector(path, file, sel);
    std::unique_ptr<WfioSceneAnim> a(new WfioSceneAnim);
    int rc = load(file, a->l);
    uint32_t nv = 0;
    if (!rc)
      rc = check_instances(file, a->l, &nv);
    if (rc)
      return rc;
    std::vector<float> rest(3 * (size_t)nv);
    a->evaluate(0, rest.data());
    for (float f : rest)
      if (!std::isfinite(f))
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: a vertex position is not finite",
                         file.c_str());
    WfScene *s = wf_scene_new();
    if (!s)
      return wfio_fail(WF_ERR_NOMEM, "out of memory");
    size_t base = 0;
    std::vector<uint32_t> starts, idx;
    std::map<const aiNode *, unsigned> seen;
    for (const Instance &in : a->l.instances) {
      const aiMesh *m = in.mesh;
      starts.assign(1, 0);
      idx.clear();
      for (unsigned f = 0; f < m->mNumFaces; f++) {
        const aiFace &fc = m->mFaces[f];
        if (fc.mNumIndices < 3)
          continue; // points and lines of a mixed mesh
        for (unsigned k = 0; k < fc.mNumIndices; k++) {
          if (fc.mIndices[k] >= m->mNumVertices) {
            wf_scene_free(s);
            return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: face index out of range",
                             file.c_str());
          }
          idx.push_back(fc.mIndices[k]);
        }
        starts.push_back((uint32_t)idx.size());
      }
      // node name, with the primitive's number when the node has several
      char name[WF_NAME_MAX];
      unsigned k = seen[in.node]++;
      const char *nn = in.node->mName.length ? in.node->mName.C_Str() : "mesh";
      if (in.node->mNumMeshes > 1)
        std::snprintf(name, sizeof(name), "%.56s-%u", nn, k);
      else
        std::snprintf(name, sizeof(name), "%.63s", nn);
      rc = wf_scene_add_node(s, name, m->mNumVertices, rest.data() + 3 * base,
                             (uint32_t)(starts.size() - 1), starts.data(), idx.data());
      if (rc) {
        wf_scene_free(s);
        return wfio_fail(rc, "%s: cannot add mesh '%s': %s", file.c_str(), name,
                         wf_strerror(rc));
      }
      base += m->mNumVertices;
    }
    *out = s;
    return WF_OK;
  } catch (const std::bad_alloc &) {
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  } catch (const std::exception &e) {
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %s", path, e.what());
  }
}

extern "C" int wfio_scene_anim_open(const char *path, const WfScene *scene,
                                    WfioSceneAnim **out, uint32_t *frames, uint32_t *vertices,
                                    double *fps)
{
  *out = nullptr;
  try {
    std::string file, sel;
    split_selector(path, file, sel);
    std::unique_ptr<WfioSceneAnim> a(new WfioSceneAnim);
    int rc = load(file, a->l);
    if (!rc)
      rc = check_instances(file, a->l, &a->vertices);
    if (rc)
      return rc;
    if (scene && scene->num_vertices != a->vertices)
      return wfio_fail(WF_ERR_MISMATCH, "%s: %u vertices, the mesh has %u", file.c_str(),
                       a->vertices, scene->num_vertices);
    const aiScene *s = a->l.scene;
    if (!sel.empty()) {
      char *end = nullptr;
      unsigned long i = std::strtoul(sel.c_str(), &end, 10);
      bool number = end && *end == 0 && std::isdigit((unsigned char)sel[0]);
      for (unsigned k = 0; k < s->mNumAnimations && !a->anim; k++)
        if (number ? k == i : sel == s->mAnimations[k]->mName.C_Str())
          a->anim = s->mAnimations[k];
      if (!a->anim)
        return wfio_fail(WF_ERR_BAD_ARG, "%s has no animation %s%s%s (it has: %s)",
                         file.c_str(), number ? "" : "'", sel.c_str(), number ? "" : "'",
                         animation_list(s).c_str());
    } else if (s->mNumAnimations) {
      a->anim = s->mAnimations[0];
    }
    if (a->anim) {
      frame_timing(a->anim, &a->t0, &a->fps, &a->frames);
      a->node_chan.assign(a->l.order.size(), nullptr);
      for (unsigned c = 0; c < a->anim->mNumChannels; c++) {
        auto it = a->l.by_name.find(a->anim->mChannels[c]->mNodeName.C_Str());
        if (it != a->l.by_name.end())
          a->node_chan[a->l.index[it->second]] = a->anim->mChannels[c];
      }
      // morph channels name the node (glTF) or the mesh; assimp's glTF
      // importer names them after the node
      a->morph.assign(a->l.instances.size(), nullptr);
      for (unsigned c = 0; c < a->anim->mNumMorphMeshChannels; c++) {
        const aiMeshMorphAnim *ch = a->anim->mMorphMeshChannels[c];
        std::string n = ch->mName.C_Str();
        for (size_t i = 0; i < a->l.instances.size(); i++) {
          const Instance &in = a->l.instances[i];
          if (n == in.node->mName.C_Str() || n == in.mesh->mName.C_Str())
            a->morph[i] = ch;
        }
      }
    }
    *frames = a->frames;
    *vertices = a->vertices;
    *fps = a->fps;
    *out = a.release();
    return WF_OK;
  } catch (const std::bad_alloc &) {
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  } catch (const std::exception &e) {
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %s", path, e.what());
  }
}

extern "C" int wfio_scene_anim_read(WfioSceneAnim *a, uint32_t k, float *frame)
{
  try {
    double t = a->fps > 0 ? a->t0 + k / a->fps : a->t0;
    a->evaluate(t, frame);
    for (size_t i = 0; i < 3 * (size_t)a->vertices; i++)
      if (!std::isfinite(frame[i]))
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "frame %u, vertex %zu is not finite", k, i / 3);
    return WF_OK;
  } catch (const std::bad_alloc &) {
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
}

extern "C" void wfio_scene_anim_close(WfioSceneAnim *a)
{
  delete a;
}
