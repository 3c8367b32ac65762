#include "pipeline/front_end.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

#include "catmull/camera.h"
#include "geometry/vertex_batch.h"
#include "setup/setup_batch.h"

namespace catmull::detail {

namespace {

// Base colour of a corner: vertex colour, else material, else 0.75 grey.
glm::vec4 corner_base(const Mesh& mesh, uint32_t i) {
  if (!mesh.colors.empty()) return mesh.colors[i];
  if (mesh.material.base_color) return *mesh.material.base_color;
  return glm::vec4(0.75f, 0.75f, 0.75f, 1.0f);
}

// Triangles the SIMD triage decides at a time (its limit: one bit each of
// a uint64_t), and 0, 1, 2, ... as the corners of a group's own vertices.
constexpr size_t kTriageGroup = 64;
const std::array<uint32_t, 3 * kTriageGroup> kGroupCorners = [] {
  std::array<uint32_t, 3 * kTriageGroup> a{};
  for (uint32_t i = 0; i < a.size(); ++i) a[i] = i;
  return a;
}();

// Splits [0, n) into `parts` contiguous ranges; range k.
inline uint64_t split(uint64_t n, int parts, int k) { return n * uint64_t(k) / uint64_t(parts); }

// The first triangle of chunk k of `parts` over n: n (1 - (1 - k/parts)^2),
// so that chunks shrink from twice the average to a small last one. The
// threads take chunks in order, and the one that takes the last waits
// for none: equal chunks left the other thread idle for about one chunk
// at the end of each frame's setup (1-2% of the engine model's frame).
inline uint64_t chunk_start(uint64_t n, int parts, int k) {
  const uint64_t rest = uint64_t(parts - k);
  return n - n * rest * rest / (uint64_t(parts) * uint64_t(parts));
}

}  // namespace

RenderStats FrontEnd::stats() const {
  RenderStats s;
  for (const FrontEndChunk& c : chunks_) {
    s.triangles_in += c.stats.triangles_in;
    s.triangles_nonfinite += c.stats.triangles_nonfinite;
    s.triangles_clipped += c.stats.triangles_clipped;
    s.triangles_culled += c.stats.triangles_culled;
    s.triangles_degenerate += c.stats.triangles_degenerate;
    s.triangles_empty += c.stats.triangles_empty;
    s.triangles_rasterized += c.stats.triangles_rasterized;
  }
  return s;
}

// FrontEnd::CornerSources of `mesh` under frame f: what corner_varyings
// would store, as the arrays it reads.
void FrontEnd::corner_sources(const FrontEndFrame& f, const Mesh& mesh, CornerSources& out) {
  static_assert(sizeof(glm::vec2) == 2 * sizeof(float) && sizeof(glm::vec3) == 3 * sizeof(float) &&
                sizeof(glm::vec4) == 4 * sizeof(float));
  const RenderOptions& o = *f.options;
  const uint32_t mask = f.params.varying_mask & ((1u << kNumVaryings) - 1);
  out.direct = false;
  if (o.shading == Shading::kFlat || o.shading == Shading::kGouraud) return;
  if (mask & ((3u << kVarB1) | (1u << kVarEyeDepth))) return;
  if ((mask & (7u << kVarNormal)) && mesh.normals.empty()) return;  // (face normals)
  // Slots slot .. slot + count - 1 from `data` (stride floats a vertex),
  // or the constant `value` where data is null.
  auto set = [&](int slot, int count, const float* data, uint32_t stride, const float* value) {
    for (int i = 0; i < count; ++i) {
      const int k = slot + i;
      out.constant[k] = data ? 0.0f : value[i];
      out.base[k] = data ? data + i : &out.constant[k];
      out.stride[k] = data ? stride : 0;
    }
  };
  static constexpr float kZero[4] = {};
  const glm::vec4 base = mesh.colors.empty() && mesh.material.base_color ? *mesh.material.base_color
                                                                       : glm::vec4(0.75f, 0.75f, 0.75f, 1.0f);
  set(kVarNormal, 3, mesh.normals.empty() ? nullptr : &mesh.normals.data()->x, 3, kZero);
  set(kVarPosition, 3, mesh.positions.empty() ? nullptr : &mesh.positions.data()->x, 3, kZero);
  set(kVarColor, 4, mesh.colors.empty() ? nullptr : &mesh.colors.data()->x, 4, &base.x);  // (corner_base)
  set(kVarUv, 2, mesh.uvs.empty() ? nullptr : &mesh.uvs.data()->x, 2, kZero);
  set(kVarTangent, 4, mesh.tangents.empty() ? nullptr : &mesh.tangents.data()->x, 4, kZero);
  out.direct = true;
}

void FrontEnd::run(const FrontEndFrame& f, int threads, int chunk_count, ThreadPool& pool, ChunkHook hook) {
  frame_ = f;
  const Scene& scene = *f.scene;
  const RenderOptions& o = *f.options;
  vertex_base_.resize(scene.meshes.size() + 1);
  triangle_base_.resize(scene.meshes.size() + 1);
  mesh_params_.resize(scene.meshes.size());
  own_vertex_stage_.resize(scene.meshes.size());
  sources_.resize(scene.meshes.size());
  uint64_t nv = 0, nt = 0;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    // A mesh whose every vertex has one corner on average (as many indices
    // as positions: a soup, an STL file) goes through the SIMD vertex stage
    // group by group in setup_chunk, where its output stays in the cache;
    // it has no range in the frame's vertex arrays.
    own_vertex_stage_[m] = f.simd && !o.ndc && mesh.indices.size() == mesh.positions.size();
    vertex_base_[m] = nv;
    triangle_base_[m] = nt;
    if (!own_vertex_stage_[m]) nv += mesh.positions.size();
    nt += mesh.triangle_count();
    SetupParams& sp = mesh_params_[m];
    sp = f.params;
    if (o.cull_single_sided && o.cull == CullMode::kNone && mesh.material.pbr && !mesh.material.double_sided)
      sp.cull = CullMode::kBack;
    sp.offset = mesh.polygon_offset;
    corner_sources(f, mesh, sources_[m]);
  }
  vertex_base_.back() = nv;
  triangle_base_.back() = nt;
  outcode_.resize(nv);
  snapped_x_.resize(nv);
  snapped_y_.resize(nv);
  snapped_r_.resize(nv);
  snapped_depth_.resize(nv);
  vertices_ = VertexSlots{outcode_.data(), snapped_x_.data(), snapped_y_.data(), snapped_r_.data(),
                          snapped_depth_.data()};

  // ---- vertex stage: outcode and snapped window position of every vertex,
  // once (a vertex is shared by ~6 triangles of a mesh; its clip position
  // is recomputed only for triangles that are clipped).
  // Each thread takes a contiguous range of vertices, mesh by mesh: the
  // fast path's SIMD stage (vertex_stage_simd) or the scalar one, which give
  // the same bits; --ndc positions are clip coordinates already (w = 1).
  pool.run(threads, [&](int k) {
    const uint64_t first = split(nv, threads, k), last = split(nv, threads, k + 1);
    size_t m = size_t(std::upper_bound(vertex_base_.begin(), vertex_base_.end(), first) - vertex_base_.begin()) - 1;
    for (uint64_t g = first; g < last; ++m) {
      const uint64_t end = std::min(last, vertex_base_[m + 1]);
      if (end <= g) continue;  // (an empty mesh, or one with its own vertex stage)
      const glm::vec3* p = scene.meshes[m].positions.data() + (g - vertex_base_[m]);
      if (o.ndc) {
        for (uint64_t i = g; i < end; ++i, ++p) {
          const glm::vec4 c(*p, 1.0f);
          if (!is_finite(*p)) {
            outcode_[i] = kOutcodeNonFinite;
            continue;
          }
          const uint8_t code = uint8_t(clip_outcode(c, f.planes));
          vertices_.store(i, code, code == 0 ? snap_vertex(c, f.params) : SnappedVertex{});
        }
      } else if (f.simd) {
        vertex_stage_simd(p, end - g, f.clip_from_world, f.planes, f.params, nullptr, vertices_.at(g));
      } else {
        vertex_stage_scalar(p, end - g, f.clip_from_world, f.planes, f.params, nullptr, vertices_.at(g));
      }
      g = end;
    }
  });

  // ---- clip and setup, chunk by chunk, each thread taking the next chunk
  // not yet taken (chunks differ in work, and so do the cores: a fixed
  // deal left one thread idle for a third of the front end). Which thread
  // sets up a chunk changes nothing in it.
  chunks_.resize(size_t(chunk_count));
  next_chunk_.store(0);
  if (thread_records_.size() < size_t(threads)) thread_records_.resize(size_t(threads));
  pool.run(threads, [&](int k) {
    ChunkRecords& records = thread_records_[size_t(k)];
    records.most = 0;
    for (int c = next_chunk_.fetch_add(1); c < chunk_count; c = next_chunk_.fetch_add(1)) {
      setup_chunk(f, chunks_[size_t(c)], records.records, chunk_start(nt, chunk_count, c),
                  chunk_start(nt, chunk_count, c + 1));
      records.most = std::max(records.most, records.records.size());
      if (hook.fn) hook.fn(hook.context, chunks_[size_t(c)], records);
    }
  });
  // Which thread takes which chunk changes from frame to frame: every
  // thread's buffers take the largest chunk's records, so that the same
  // scene again allocates nothing.
  size_t most = 0;
  for (int k = 0; k < threads; ++k) most = std::max(most, thread_records_[size_t(k)].most);
  for (ChunkRecords& r : thread_records_) {
    r.records.reserve(most);
    r.record_tile.reserve(most);
  }
}

namespace {

// The planes of a triangle inside every clip plane that setup_geometry
// kept (geo, swapped), into st: one function for setup_chunk and
// setup_on_demand, so that both give the same bits.
void set_up_inside(const SnappedVertex s[3], const TriangleGeometry& geo, bool swapped, const ClipVertex cv[3],
                   const SetupParams& sp, uint32_t id, uint32_t mesh, const glm::vec4& flat_color, SetupTriangle& st) {
  static_cast<TriangleGeometry&>(st) = geo;
  const ClipVertex* v[3] = {&cv[0], &cv[1], &cv[2]};
  setup_planes(s, v, swapped, sp, st);
  st.id = id;
  st.mesh = mesh;
  st.flat_color = flat_color;
}

}  // namespace

void FrontEnd::corner_varyings(const FrontEndFrame& f, size_t m, uint64_t t, bool inside, ClipVertex cv[3],
                               glm::vec4& flat_color) const {
  const RenderOptions& o = *f.options;
  const Lighting& lighting = f.fc->lighting;
  const uint32_t mask = f.params.varying_mask;
  auto needs = [&](int slot, int count) { return (mask >> slot) & ((1u << count) - 1); };
  const bool need_normal = needs(kVarNormal, 3) || o.shading == Shading::kGouraud;
  const bool need_color = needs(kVarColor, 4) != 0;
  // The face normal: for meshes without normals, and for flat and Gouraud
  // shading (which read it whatever the mesh has).
  const bool face_n_always = o.shading == Shading::kFlat || o.shading == Shading::kGouraud;
  const Mesh& mesh = f.scene->meshes[m];
  const uint32_t* idx = &mesh.indices[3 * t];
  const glm::vec3* p[3] = {&mesh.positions[idx[0]], &mesh.positions[idx[1]], &mesh.positions[idx[2]]};
  // Face normal (counter-clockwise front), for meshes without normals and
  // for flat and Gouraud shading. With --ndc the space is NDC, where z
  // points away from the viewer, so the same winding gives the opposite sign.
  glm::vec3 face_n(0.0f);
  if (face_n_always || (need_normal && mesh.normals.empty())) {
    face_n = safe_normalize(glm::cross(*p[1] - *p[0], *p[2] - *p[0]));
    if (o.ndc) face_n = -face_n;
  }
  for (int k = 0; k < 3; ++k) {
    ClipVertex& c = cv[k];
    if (!inside) {
      // Only clipping reads the clip position (setup_planes has the
      // snapped vertex), and it reads every varying slot.
      c.clip = o.ndc ? glm::vec4(*p[k], 1.0f) : transform_to_clip(f.clip_from_world, *p[k]);  // the vertex stage's bits
      std::fill(std::begin(c.var), std::end(c.var), 0.0f);
    }
    if (needs(kVarB1, 2)) {
      c.var[kVarB1] = k == 1 ? 1.0f : 0.0f;
      c.var[kVarB2] = k == 2 ? 1.0f : 0.0f;
    }
    const glm::vec3 n = need_normal ? (mesh.normals.empty() ? face_n : mesh.normals[idx[k]]) : glm::vec3(0.0f);
    if (needs(kVarNormal, 3))
      for (int i = 0; i < 3; ++i) c.var[kVarNormal + i] = n[i];
    if (needs(kVarPosition, 3))
      for (int i = 0; i < 3; ++i) c.var[kVarPosition + i] = (*p[k])[i];
    if (need_color) {
      const glm::vec4 base = corner_base(mesh, idx[k]);
      glm::vec4 color = base;
      if (o.shading == Shading::kGouraud) {
        const glm::vec3 nn = safe_normalize(n);
        const glm::vec3 v = lighting.view_dir(*p[k]);
        // Per-vertex lighting cannot know the screen winding yet: face the
        // normal towards the viewer as a back face's flip would.
        const glm::vec3 nf = glm::dot(face_n, v) < 0.0f ? -nn : nn;
        color = glm::vec4(blinn_phong(glm::vec3(base), nf, lighting.light_dir, v), base.a);
      }
      for (int i = 0; i < 4; ++i) c.var[kVarColor + i] = color[i];
    }
    if (needs(kVarUv, 2)) {
      const glm::vec2 uv = mesh.uvs.empty() ? glm::vec2(0.0f) : mesh.uvs[idx[k]];
      c.var[kVarUv] = uv.x;
      c.var[kVarUv + 1] = uv.y;
    }
    if (needs(kVarEyeDepth, 1)) c.var[kVarEyeDepth] = -transform_to_clip(f.eye_from_world, *p[k]).z;
    if (needs(kVarTangent, 4)) {
      const glm::vec4 tangent = mesh.tangents.empty() ? glm::vec4(0.0f) : mesh.tangents[idx[k]];
      for (int i = 0; i < 4; ++i) c.var[kVarTangent + i] = tangent[i];
    }
  }
  flat_color = glm::vec4(0.0f);
  if (o.shading == Shading::kFlat) {
    const glm::vec3 centroid = (*p[0] + *p[1] + *p[2]) / 3.0f;
    const glm::vec4 base = (corner_base(mesh, idx[0]) + corner_base(mesh, idx[1]) +
                            corner_base(mesh, idx[2])) / 3.0f;
    const glm::vec3 v = lighting.view_dir(centroid);
    const glm::vec3 n = glm::dot(face_n, v) < 0.0f ? -face_n : face_n;
    flat_color = glm::vec4(blinn_phong(glm::vec3(base), n, lighting.light_dir, v), base.a);
  }
}

void FrontEnd::setup_on_demand(const BinRecord& r, SetupTriangle& out) const {
  const FrontEndFrame& f = frame_;
  const size_t m = r.mesh;
  const uint64_t t = uint64_t(r.id) - triangle_base_[m];
  const uint32_t* idx = &f.scene->meshes[m].indices[3 * t];
  // setup_chunk's `process` on the frame's vertex arrays found this
  // triangle inside every plane and kept it (setup on demand leaves out
  // meshes with their own vertex stage), and the record holds what
  // setup_geometry and setup_planes made of it then: the oriented
  // vertices (vertex 0 first, 1 and 2 swapped for a counter-clockwise
  // one), the depth and 1/w planes and the polygon offset. What is left to
  // read is whether the swap happened (the snapped vertex 1 is the
  // record's, else setup swapped it: the two differ, or the area were 0)
  // and each corner's 1/w.
  const uint64_t base = vertex_base_[m];
  const uint64_t slot1 = base + idx[1];
  const bool swapped = !(vertices_.x[slot1] == r.x[1] && vertices_.y[slot1] == r.y[1]);
  TriangleGeometry& geo = out;
  for (int k = 0; k < 3; ++k) geo.x[k] = r.x[k], geo.y[k] = r.y[k];
  geo.area2 = int64_t(r.x[1] - r.x[0]) * (r.y[2] - r.y[0]) - int64_t(r.x[2] - r.x[0]) * (r.y[1] - r.y[0]);
  const SetupParams& sp = mesh_params_[m];
  const SampleBox box = sample_box(r.x, r.y, sp.sample_lo, sp.sample_hi, sp.width, sp.height);
  geo.min_x = box.min_x, geo.max_x = box.max_x, geo.min_y = box.min_y, geo.max_y = box.max_y;
  geo.back_facing = !swapped;  // (setup_geometry: back iff area2 > 0, swapped iff area2 < 0)
  out.depth = r.depth;
  out.depth_offset = r.depth_offset;
  out.inv_w = r.inv_w;
  // The caller's order (before the swap), as setup_planes takes it.
  const int o1 = swapped ? 2 : 1, o2 = swapped ? 1 : 2;
  if (const CornerSources& cs = sources_[m]; cs.direct) {
    // The varyings straight from the mesh: the oriented corners' vertices
    // (the caller's 0, o1, o2) and 1/w.
    const uint32_t vertex[3] = {idx[0], idx[o1], idx[o2]};
    const float rw[3] = {vertices_.r[base + vertex[0]], vertices_.r[base + vertex[1]], vertices_.r[base + vertex[2]]};
    varying_planes_of([&](int i, int k) { return cs.base[k][size_t(cs.stride[k]) * vertex[i]]; }, rw,
                      plane_basis(r.x[0], r.y[0], r.x[1], r.y[1], r.x[2], r.y[2]), sp, out);
    out.id = r.id;
    out.mesh = r.mesh;
    out.flat_color = glm::vec4(0.0f);
    return;
  }
  SnappedVertex s[3];
  s[0] = SnappedVertex{r.x[0], r.y[0], vertices_.r[base + idx[0]], 0.0f, true};
  s[1] = SnappedVertex{r.x[o1], r.y[o1], vertices_.r[slot1], 0.0f, true};
  s[2] = SnappedVertex{r.x[o2], r.y[o2], vertices_.r[base + idx[2]], 0.0f, true};
  ClipVertex cv[3];
  glm::vec4 flat_color;
  corner_varyings(f, m, t, true, cv, flat_color);
  const ClipVertex* v[3] = {&cv[0], &cv[1], &cv[2]};
  setup_varying_planes(s, v, swapped, sp, out);
  out.id = r.id;
  out.mesh = r.mesh;
  out.flat_color = flat_color;
}

void FrontEnd::prefetch_setup(const BinRecord& r, int step) const {
  const Mesh& mesh = frame_.scene->meshes[r.mesh];
  const uint32_t* idx = &mesh.indices[3 * (uint64_t(r.id) - triangle_base_[r.mesh])];
  if (step == 0) {
    __builtin_prefetch(idx);
    return;
  }
  const uint32_t mask = frame_.params.varying_mask;
  for (int k = 0; k < 3; ++k) {
    const uint32_t i = idx[k];
    const uint64_t slot = vertex_base_[r.mesh] + i;
    if (k == 1) {  // (the swap test's)
      __builtin_prefetch(vertices_.x + slot);
      __builtin_prefetch(vertices_.y + slot);
    }
    __builtin_prefetch(vertices_.r + slot);
    __builtin_prefetch(mesh.positions.data() + i);
    if (!mesh.normals.empty() && ((mask >> kVarNormal) & 7)) __builtin_prefetch(mesh.normals.data() + i);
    if (!mesh.uvs.empty() && ((mask >> kVarUv) & 3)) __builtin_prefetch(mesh.uvs.data() + i);
    if (!mesh.colors.empty()) __builtin_prefetch(mesh.colors.data() + i);
  }
}

void FrontEnd::setup_chunk(const FrontEndFrame& f, FrontEndChunk& chunk, TargetVector<BinRecord>& records,
                           uint64_t first, uint64_t last) const {
  const Scene& scene = *f.scene;
  const RenderOptions& o = *f.options;

  chunk.triangles.clear();
  chunk.transparent.clear();
  records.clear();
  chunk.records_only = 0;
  chunk.stats = RenderStats{};
  RenderStats& stats = chunk.stats;
  stats.triangles_in = last - first;
  if (first >= last) return;
  size_t mesh_index = size_t(std::upper_bound(triangle_base_.begin(), triangle_base_.end(), first) - triangle_base_.begin()) - 1;

  // Which of mesh m's kept triangles get a bin record alone: all of an
  // opaque mesh's in visibility rendering from the records
  // (FrontEndFrame::records_only), or those inside every clip plane under
  // setup on demand (which finds a triangle from its id: every id must
  // fit, and rebuilds from the frame's vertex arrays: not a mesh with its
  // own vertex stage).
  struct RecordsAlone {
    bool all = false, inside = false;
  };
  auto records_alone = [&](size_t m) {
    const MaterialBinding& mat = f.fc->materials[m];
    const bool opaque = !mat.alpha_mask && !mat.transparent;
    RecordsAlone r;
    r.all = f.records_only && opaque;
    r.inside = r.all || (f.on_demand && opaque && !own_vertex_stage_[m] && triangle_base_.back() <= UINT32_MAX);
    return r;
  };

  // Triangle g of mesh m, one by one (the scalar front end), its corners'
  // vertex-stage output at vs[slot[0..2]].
  auto process = [&](uint64_t g, size_t m, const VertexSlots& vs, const uint64_t slot[3]) {
    const SetupParams& sp = mesh_params_[m];
    const MaterialBinding& mat = f.fc->materials[m];
    // Where the mesh's set-up triangles go: transparent ones after the opaque.
    std::vector<SetupTriangle>& out =
        mat.transparent && o.transparency != Transparency::kUnsorted ? chunk.transparent : chunk.triangles;
    const uint64_t t = g - triangle_base_[m];
    const RecordsAlone alone = records_alone(m);
    const bool record_only = alone.all;
    // The fast path's bin record of a kept triangle, after `out` took it
    // (or, record_only, instead).
    auto keep = [&](const SetupTriangle& st, const std::vector<SetupTriangle>& list) {
      if (record_only) {
        records.push_back(bin_record(st, kNoSetupTriangle));
        ++chunk.records_only;
      } else if (f.simd && &list == &chunk.triangles) {
        records.push_back(bin_record(st, uint32_t(list.size() - 1)));
      }
    };
    const uint8_t oc[3] = {vs.outcode[slot[0]], vs.outcode[slot[1]], vs.outcode[slot[2]]};
    if ((oc[0] | oc[1] | oc[2]) & kOutcodeNonFinite) {
      ++stats.triangles_nonfinite;
      return;
    }
    if (oc[0] & oc[1] & oc[2] & kOutcodePlanes) {  // clip_triangle's kOutside
      ++stats.triangles_clipped;
      return;
    }
    // (A corner inside whose snapping failed makes the triangle degenerate
    // in setup_geometry.)
    const bool inside = ((oc[0] | oc[1] | oc[2]) & kOutcodePlanes) == 0;
    const uint32_t id = uint32_t(g);

    // A triangle inside every clip plane is decided from its snapped
    // vertices before any varying is built: most small triangles end here.
    TriangleGeometry geo;
    bool swapped = false;
    SnappedVertex s[3];
    if (inside) {
      for (int k = 0; k < 3; ++k) s[k] = vs.snapped(slot[k]);
      // (On the fast path a triangle with no outcode bit at all was decided
      // kept by the triage: setup_geometry only fills geo.)
      const bool triaged = f.simd && (oc[0] | oc[1] | oc[2]) == 0;
      const SetupResult sr = setup_geometry(s, sp, geo, swapped, triaged);
      if (sr == SetupResult::kCulled) {
        ++stats.triangles_culled;
        return;
      }
      if (sr == SetupResult::kDegenerate) {
        ++stats.triangles_degenerate;
        return;
      }
      if (sr == SetupResult::kEmpty) {
        ++stats.triangles_empty;
        return;
      }
      // A record alone (visibility, or setup on demand): only the planes
      // of depth and 1/w, and no corner varyings.
      if (alone.inside) {
        SetupTriangle local(geo);
        SetupParams planes_only = sp;
        planes_only.varying_mask = 0;
        const ClipVertex* none[3] = {nullptr, nullptr, nullptr};  // (no varying read)
        setup_planes(s, none, swapped, planes_only, local);
        local.id = id;
        local.mesh = uint32_t(m);
        records.push_back(bin_record(local, record_only ? kNoSetupTriangle : kSetupOnDemand));
        ++chunk.records_only;
        return;
      }
    }

    // The corners' varyings (only the slots the frame needs).
    ClipVertex cv[3];
    glm::vec4 flat_color;
    corner_varyings(f, m, t, inside, cv, flat_color);

    if (inside) {
      set_up_inside(s, geo, swapped, cv, sp, id, uint32_t(m), flat_color, out.emplace_back());
      keep(out.back(), out);
      return;
    }

    ClipVertex poly[kMaxClipVertices];
    int count = 3;
    const ClipResult cr = clip_triangle(cv, f.planes, poly, count);
    ++stats.triangles_clipped;
    if (cr == ClipResult::kOutside) return;
    const ClipVertex* verts = cr == ClipResult::kInside ? cv : poly;
    for (int k = 1; k + 1 < count; ++k) {
      SetupTriangle st;
      const SetupResult sr = setup_triangle(verts[0], verts[k], verts[k + 1], sp, st);
      if (sr == SetupResult::kCulled) {
        ++stats.triangles_culled;
        continue;
      }
      if (sr == SetupResult::kDegenerate) {
        ++stats.triangles_degenerate;
        continue;
      }
      if (sr == SetupResult::kEmpty) {
        ++stats.triangles_empty;
        continue;
      }
      st.id = id;
      st.mesh = uint32_t(m);
      st.flat_color = flat_color;
      if (!record_only) out.push_back(st);
      keep(st, out);
    }
  };

  // Where a triangle's corners are in the frame's vertex arrays.
  auto global_slots = [&](uint64_t g, size_t m, uint64_t slot[3]) {
    const uint32_t* idx = &scene.meshes[m].indices[3 * (g - triangle_base_[m])];
    for (int k = 0; k < 3; ++k) slot[k] = vertex_base_[m] + idx[k];
  };
  // A group's own vertex-stage output (own_vertex_stage meshes): corner k
  // of its triangle i at 3 i + k.
  alignas(64) glm::vec3 group_positions[3 * kTriageGroup];
  alignas(64) uint8_t group_outcode[3 * kTriageGroup];
  alignas(64) int32_t group_x[3 * kTriageGroup], group_y[3 * kTriageGroup];
  alignas(64) float group_r[3 * kTriageGroup], group_depth[3 * kTriageGroup];
  const VertexSlots group{group_outcode, group_x, group_y, group_r, group_depth};
  RecordPlanes planes[kTriageGroup];  // record_planes' output for a group

  for (uint64_t g = first; g < last;) {
    while (g >= triangle_base_[mesh_index + 1]) ++mesh_index;
    const size_t m = mesh_index;
    const uint64_t mesh_end = std::min(last, triangle_base_[m + 1]);
    if (!f.simd) {
      for (; g < mesh_end; ++g) {
        uint64_t slot[3];
        global_slots(g, m, slot);
        process(g, m, vertices_, slot);
      }
      continue;
    }
    // The fast path: triangles that setup would cull, find degenerate or
    // empty are decided kTriageGroup at a time in SIMD (triage_triangles);
    // the rest go through `process`, in order.
    const Mesh& mesh = scene.meshes[m];
    const uint32_t* indices = mesh.indices.data();
    // The kept triangles inside every plane that `process` would keep as a
    // record alone (visibility, or setup on demand) get it from
    // record_planes, in SIMD, when the mesh has no polygon offset; the
    // same decision as `process`, with the same bits.
    const RecordsAlone alone = records_alone(m);
    const PolygonOffset& offset = mesh_params_[m].offset;
    const bool batch_records = alone.inside && offset.factor == 0.0f && offset.units == 0.0f;
    const uint32_t record_index = alone.all ? kNoSetupTriangle : kSetupOnDemand;
    // Triangle tri's record, from record_planes.
    auto push_planes = [&](const RecordPlanes& rp, uint64_t tri) {
      BinRecord& r = records.emplace_back();
      for (int k = 0; k < 3; ++k) r.x[k] = rp.x[k], r.y[k] = rp.y[k];
      r.depth = rp.depth;
      r.depth_offset = 0.0f;  // (polygon_offset's, without an offset)
      r.inv_w = rp.inv_w;
      r.id = uint32_t(tri);
      r.mesh = uint32_t(m);
      r.index = record_index;
      ++chunk.records_only;
    };
    while (g < mesh_end) {
      const size_t n = size_t(std::min<uint64_t>(kTriageGroup, mesh_end - g));
      const uint32_t* idx = indices + 3 * (g - triangle_base_[m]);
      TriageCounts counts;
      uint64_t rest;
      if (own_vertex_stage_[m]) {
        // The group's corners through the vertex stage here, in order (in
        // place when they are consecutive in the mesh: a soup).
        uint32_t differs = 0;
        for (uint32_t j = 0; j < uint32_t(3 * n); ++j) differs |= idx[j] ^ (idx[0] + j);
        const glm::vec3* p = mesh.positions.data() + idx[0];
        if (differs != 0) {
          for (size_t j = 0; j < 3 * n; ++j) group_positions[j] = mesh.positions[idx[j]];
          p = group_positions;
        }
        vertex_stage_simd(p, 3 * n, f.clip_from_world, f.planes, f.params, nullptr, group);
        rest = triage_triangles(kGroupCorners.data(), n, 0, group, mesh_params_[m], counts);
        const uint64_t made = batch_records ? record_planes(kGroupCorners.data(), n, 0, group, rest, planes) : 0;
        for (; rest; rest &= rest - 1) {
          const uint64_t i = uint64_t(std::countr_zero(rest));
          if ((made >> i) & 1) {
            push_planes(planes[i], g + i);
            continue;
          }
          const uint64_t slot[3] = {3 * i, 3 * i + 1, 3 * i + 2};
          process(g + i, m, group, slot);
        }
      } else {
        rest = triage_triangles(idx, n, vertex_base_[m], vertices_, mesh_params_[m], counts);
        const uint64_t made = batch_records ? record_planes(idx, n, vertex_base_[m], vertices_, rest, planes) : 0;
        for (; rest; rest &= rest - 1) {
          const uint64_t i = g + uint64_t(std::countr_zero(rest));
          if ((made >> (i - g)) & 1) {
            push_planes(planes[i - g], i);
            continue;
          }
          uint64_t slot[3];
          global_slots(i, m, slot);
          process(i, m, vertices_, slot);
        }
      }
      stats.triangles_clipped += counts.outside;
      stats.triangles_culled += counts.culled;
      stats.triangles_degenerate += counts.degenerate;
      stats.triangles_empty += counts.empty;
      g += n;
    }
  }
  stats.triangles_rasterized = chunk.triangles.size() + chunk.transparent.size() + chunk.records_only;
}

}  // namespace catmull::detail
