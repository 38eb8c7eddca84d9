// ozz-animation 0.16.0 timed on the workloads of `rigkit bench core` and `rigkit bench ik`.
// Written for rigkit; links ozz built from its own sources by build.sh (nothing of ozz is in
// the project). The workloads are rigkit's own, read from the file `rigkit bench` writes
// (format: crates/rigkit-bench/src/ozz.rs), so both sides run on the same numbers.
//
//   harness WORKLOADS SAMPLES SAMPLE_MS IK_CALLS [GROUP...]
//
// GROUPs (default all): skin, fk, sampling, layers (blend and frame), ik, meshes.
//
// Cases, timed as rigkit's `time_calls` times its rows (calibrated calls per sample of about
// SAMPLE_MS, SAMPLES samples, the functions of a group in turns sample by sample):
//   skin_lbs   SkinningJob, 4 influences, positions + normals, 1 thread
//   fk         LocalToModelJob over the whole skeleton
//   sampling   SamplingJob, the dense clip played forward (its context kept)
//   blend      BlendingJob, 3 layers of the character's poses
//   frame      3 SamplingJobs, BlendingJob, LocalToModelJob, palette (model x inverse bind)
//   ik_two_bone IKTwoBoneJob on model matrices, per target the mean of IK_CALLS calls, median
//              over the targets (as rigkit's IK table)
//   skin_real_lbs SkinningJob over every real mesh of the file (KayKit_Knight's, the procedural
//              humanoid), positions + normals, 1 thread, each mesh partitioned by influence
//              count as ozz's own samples do (a vertex counts its non-zero weights; one job per
//              count, `influences_count` = that count); the partitioning is not timed
// Prints "ozz BUILD" then one line per case: "CASE MEDIAN_NS BEST_NS" (time of one call).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ozz/animation/offline/animation_builder.h"
#include "ozz/animation/offline/raw_animation.h"
#include "ozz/animation/offline/raw_skeleton.h"
#include "ozz/animation/offline/skeleton_builder.h"
#include "ozz/animation/runtime/animation.h"
#include "ozz/animation/runtime/blending_job.h"
#include "ozz/animation/runtime/ik_two_bone_job.h"
#include "ozz/animation/runtime/local_to_model_job.h"
#include "ozz/animation/runtime/sampling_job.h"
#include "ozz/animation/runtime/skeleton.h"
#include "ozz/base/maths/simd_math.h"
#include "ozz/base/maths/simd_quaternion.h"
#include "ozz/base/maths/soa_transform.h"
#include "ozz/geometry/runtime/skinning_job.h"

namespace oa = ozz::animation;
namespace om = ozz::math;

// --- Reading the workload file ------------------------------------------------------------

struct Reader {
  std::vector<unsigned char> bytes;
  size_t at = 0;
  void need(size_t n) {
    if (at + n > bytes.size()) {
      std::fprintf(stderr, "harness: workload file is truncated\n");
      std::exit(1);
    }
  }
  uint32_t u32() {
    need(4);
    uint32_t v;
    std::memcpy(&v, &bytes[at], 4);
    at += 4;
    return v;
  }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  float f32() {
    need(4);
    float v;
    std::memcpy(&v, &bytes[at], 4);
    at += 4;
    return v;
  }
  std::vector<float> floats(size_t n) {
    std::vector<float> v(n);
    for (auto& x : v) x = f32();
    return v;
  }
  std::vector<uint16_t> u16s(size_t n) {
    need(2 * n);
    std::vector<uint16_t> v(n);
    std::memcpy(v.data(), &bytes[at], 2 * n);
    at += 2 * n;
    return v;
  }
};

// A 3x4 row-major affine matrix (rows of rotation/scale, translation last) as ozz's columns.
static om::Float4x4 affine(Reader& r) {
  float m[12];
  for (float& x : m) x = r.f32();
  om::Float4x4 out;
  for (int c = 0; c < 4; ++c)
    out.cols[c] = om::simd_float4::Load(m[c], m[4 + c], m[8 + c], c == 3 ? 1.f : 0.f);
  return out;
}

struct Trs {
  float t[3], r[4], s[3];
};

static Trs trs(Reader& r) {
  Trs v;
  for (float& x : v.t) x = r.f32();
  for (float& x : v.r) x = r.f32();
  for (float& x : v.s) x = r.f32();
  return v;
}

// A skeleton of `parents` (each parent before its child) with rest poses `rest`, and for each
// rigkit joint its index in ozz's (depth-first) order.
static ozz::unique_ptr<oa::Skeleton> skeleton(const std::vector<int32_t>& parents,
                                              const std::vector<Trs>& rest,
                                              std::vector<int>* ozz_index) {
  const size_t n = parents.size();
  std::vector<std::vector<size_t>> children(n);
  std::vector<size_t> roots;
  for (size_t i = 0; i < n; ++i) (parents[i] < 0 ? roots : children[parents[i]]).push_back(i);
  std::function<void(size_t, oa::offline::RawSkeleton::Joint*)> fill =
      [&](size_t i, oa::offline::RawSkeleton::Joint* j) {
        j->name = "j" + std::to_string(i);
        const Trs& p = rest[i];
        j->transform.translation = om::Float3(p.t[0], p.t[1], p.t[2]);
        j->transform.rotation = om::Quaternion(p.r[0], p.r[1], p.r[2], p.r[3]);
        j->transform.scale = om::Float3(p.s[0], p.s[1], p.s[2]);
        j->children.resize(children[i].size());
        for (size_t k = 0; k < children[i].size(); ++k) fill(children[i][k], &j->children[k]);
      };
  oa::offline::RawSkeleton raw;
  raw.roots.resize(roots.size());
  for (size_t k = 0; k < roots.size(); ++k) fill(roots[k], &raw.roots[k]);
  auto built = oa::offline::SkeletonBuilder()(raw);
  if (!built) {
    std::fprintf(stderr, "harness: SkeletonBuilder failed\n");
    std::exit(1);
  }
  ozz_index->assign(n, -1);
  for (int k = 0; k < built->num_joints(); ++k)
    (*ozz_index)[std::atoi(built->joint_names()[k] + 1)] = k;
  return built;
}

// Local poses in SoA, joint i of rigkit at lane ozz_index[i].
static std::vector<om::SoaTransform> soa(const std::vector<Trs>& pose,
                                         const std::vector<int>& ozz_index) {
  const size_t n = pose.size(), soa_n = (n + 3) / 4;
  std::vector<Trs> by_ozz(soa_n * 4, Trs{{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}});
  for (size_t i = 0; i < n; ++i) by_ozz[ozz_index[i]] = pose[i];
  std::vector<om::SoaTransform> out(soa_n);
  for (size_t k = 0; k < soa_n; ++k) {
    const Trs* p = &by_ozz[4 * k];
    auto load = [&](int which, int c) {
      auto get = [&](int l) {
        return which == 0 ? p[l].t[c] : which == 1 ? p[l].r[c] : p[l].s[c];
      };
      return om::simd_float4::Load(get(0), get(1), get(2), get(3));
    };
    out[k].translation = {load(0, 0), load(0, 1), load(0, 2)};
    out[k].rotation = {load(1, 0), load(1, 1), load(1, 2), load(1, 3)};
    out[k].scale = {load(2, 0), load(2, 1), load(2, 2)};
  }
  return out;
}

// A clip: `keys` times, then per rigkit joint its T, R and S keys; tracks placed in ozz order.
static ozz::unique_ptr<oa::Animation> clip(Reader& r, size_t joints,
                                           const std::vector<int>& ozz_index) {
  const uint32_t keys = r.u32();
  std::vector<float> times = r.floats(keys);
  oa::offline::RawAnimation raw;
  raw.duration = times.back() - times.front();
  raw.tracks.resize(joints);
  for (size_t j = 0; j < joints; ++j) {
    auto& track = raw.tracks[ozz_index[j]];
    for (uint32_t k = 0; k < keys; ++k) {
      float x = r.f32(), y = r.f32(), z = r.f32();
      track.translations.push_back({times[k] - times[0], om::Float3(x, y, z)});
    }
    for (uint32_t k = 0; k < keys; ++k) {
      float x = r.f32(), y = r.f32(), z = r.f32(), w = r.f32();
      track.rotations.push_back({times[k] - times[0], om::Quaternion(x, y, z, w)});
    }
    for (uint32_t k = 0; k < keys; ++k) {
      float x = r.f32(), y = r.f32(), z = r.f32();
      track.scales.push_back({times[k] - times[0], om::Float3(x, y, z)});
    }
  }
  auto built = oa::offline::AnimationBuilder()(raw);
  if (!built) {
    std::fprintf(stderr, "harness: AnimationBuilder failed\n");
    std::exit(1);
  }
  return built;
}

// --- Timing, as crates/rigkit-bench/src/timer.rs ------------------------------------------

using Clock = std::chrono::steady_clock;

static double mean_call_ns(uint64_t calls, const std::function<void()>& f) {
  auto t = Clock::now();
  for (uint64_t i = 0; i < calls; ++i) f();
  return std::chrono::duration<double, std::nano>(Clock::now() - t).count() / double(calls);
}

struct Timing {
  double median, best;
};

static std::vector<Timing> time_calls(int samples, double sample_ms,
                                      const std::vector<std::function<void()>>& fs) {
  std::vector<uint64_t> per_sample;
  for (auto& f : fs) {
    auto t = Clock::now();
    uint64_t calls = 0;
    while (calls == 0 ||
           std::chrono::duration<double, std::milli>(Clock::now() - t).count() < sample_ms / 4) {
      f();
      ++calls;
    }
    per_sample.push_back(calls * 4);
  }
  std::vector<std::vector<double>> times(fs.size());
  for (int s = 0; s < std::max(samples, 1); ++s)
    for (size_t i = 0; i < fs.size(); ++i) times[i].push_back(mean_call_ns(per_sample[i], fs[i]));
  std::vector<Timing> out;
  for (auto& t : times) {
    std::sort(t.begin(), t.end());
    out.push_back({t[t.size() / 2], t[0]});
  }
  return out;
}

static volatile float sink;

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s WORKLOADS SAMPLES SAMPLE_MS IK_CALLS [GROUP...]\n", argv[0]);
    return 2;
  }
  auto want = [&](const char* group) {
    if (argc == 5) return true;
    for (int a = 5; a < argc; ++a)
      if (std::strcmp(argv[a], group) == 0) return true;
    return false;
  };
  const int samples = std::atoi(argv[2]);
  const double sample_ms = std::atof(argv[3]);
  const uint64_t ik_calls = std::strtoull(argv[4], nullptr, 10);
  Reader r;
  if (FILE* f = std::fopen(argv[1], "rb")) {
    unsigned char buf[1 << 16];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) r.bytes.insert(r.bytes.end(), buf, buf + n);
    std::fclose(f);
  } else {
    std::fprintf(stderr, "harness: %s: cannot open\n", argv[1]);
    return 1;
  }
  r.need(8);
  if (std::memcmp(r.bytes.data(), "RKOZZ002", 8) != 0) {
    std::fprintf(stderr, "harness: %s: not a rigkit ozz workload file\n", argv[1]);
    return 1;
  }
  r.at = 8;
#if defined(__AVX2__)
  std::printf("ozz 0.16.0 native (AVX2%s)\n",
#if defined(__FMA__)
              ", FMA"
#else
              ""
#endif
  );
#elif defined(__AVX__)
  std::printf("ozz 0.16.0 native (AVX)\n");
#else
  std::printf("ozz 0.16.0 sse2\n");
#endif

  // Skinning.
  const uint32_t nv = r.u32(), width = r.u32(), nj = r.u32();
  std::vector<om::Float4x4> palette;
  for (uint32_t j = 0; j < nj; ++j) palette.push_back(affine(r));
  std::vector<uint16_t> indices = r.u16s(size_t(nv) * width);
  std::vector<float> weights = r.floats(size_t(nv) * width);
  std::vector<float> positions = r.floats(size_t(nv) * 3), normals = r.floats(size_t(nv) * 3);
  std::vector<float> out_p(size_t(nv) * 3), out_n(size_t(nv) * 3);
  ozz::geometry::SkinningJob skin;
  skin.vertex_count = int(nv);
  skin.influences_count = int(width);
  skin.joint_matrices = ozz::make_span(palette);
  skin.joint_indices = ozz::make_span(indices);
  skin.joint_indices_stride = sizeof(uint16_t) * width;
  // ozz reads influences_count - 1 weights per vertex (the last is 1 - their sum): rigkit's
  // weights are normalised, so the stride is rigkit's and the last weight goes unread.
  skin.joint_weights = ozz::make_span(weights);
  skin.joint_weights_stride = sizeof(float) * width;
  skin.in_positions = ozz::make_span(positions);
  skin.in_positions_stride = 3 * sizeof(float);
  skin.in_normals = ozz::make_span(normals);
  skin.in_normals_stride = 3 * sizeof(float);
  skin.out_positions = ozz::make_span(out_p);
  skin.out_positions_stride = 3 * sizeof(float);
  skin.out_normals = ozz::make_span(out_n);
  skin.out_normals_stride = 3 * sizeof(float);
  if (!skin.Run()) {
    std::fprintf(stderr, "harness: SkinningJob is not valid\n");
    return 1;
  }

  // FK.
  const uint32_t fk_n = r.u32();
  std::vector<int32_t> fk_parents(fk_n);
  for (auto& p : fk_parents) p = r.i32();
  std::vector<Trs> fk_local(fk_n);
  for (auto& t : fk_local) t = trs(r);
  std::vector<int> fk_index;
  auto fk_skel = skeleton(fk_parents, std::vector<Trs>(fk_n, Trs{{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}}),
                          &fk_index);
  std::vector<om::SoaTransform> fk_in = soa(fk_local, fk_index);
  std::vector<om::Float4x4> fk_out(fk_n);
  oa::LocalToModelJob fk;
  fk.skeleton = fk_skel.get();
  fk.input = ozz::make_span(fk_in);
  fk.output = ozz::make_span(fk_out);
  if (!fk.Run()) {
    std::fprintf(stderr, "harness: LocalToModelJob is not valid\n");
    return 1;
  }

  // Sampling: tracks in rigkit's order (no skeleton involved).
  const uint32_t s_n = r.u32();
  const float step = r.f32();
  std::vector<int> identity(s_n);
  for (uint32_t j = 0; j < s_n; ++j) identity[j] = int(j);
  auto s_anim = clip(r, s_n, identity);
  oa::SamplingJob::Context s_context{int(s_n)};
  std::vector<om::SoaTransform> s_out((s_n + 3) / 4);
  float s_time = 0.f;
  auto sample = [&] {
    s_time = std::fmod(s_time + step, s_anim->duration());
    oa::SamplingJob job;
    job.animation = s_anim.get();
    job.context = &s_context;
    job.ratio = s_time / s_anim->duration();
    job.output = ozz::make_span(s_out);
    job.Run();
  };

  // The layered character.
  const uint32_t l_n = r.u32();
  std::vector<int32_t> l_parents(l_n);
  for (auto& p : l_parents) p = r.i32();
  std::vector<Trs> l_rest(l_n);
  for (auto& t : l_rest) t = trs(r);
  std::vector<int> l_index;
  auto l_skel = skeleton(l_parents, l_rest, &l_index);
  std::vector<ozz::unique_ptr<oa::Animation>> l_anims;
  for (int c = 0; c < 3; ++c) l_anims.push_back(clip(r, l_n, l_index));
  float l_weights[3];
  for (float& w : l_weights) w = r.f32();
  std::vector<om::Float4x4> inverse_bind(l_n);  // in ozz order
  for (uint32_t j = 0; j < l_n; ++j) inverse_bind[l_index[j]] = affine(r);
  const size_t l_soa = size_t(l_skel->num_soa_joints());
  std::vector<std::unique_ptr<oa::SamplingJob::Context>> l_contexts;
  for (int c = 0; c < 3; ++c) l_contexts.emplace_back(new oa::SamplingJob::Context(int(l_n)));
  std::vector<std::vector<om::SoaTransform>> l_poses(3, std::vector<om::SoaTransform>(l_soa));
  std::vector<om::SoaTransform> l_blended(l_soa);
  std::vector<om::Float4x4> l_model(l_n), l_palette(l_n);
  oa::BlendingJob::Layer layers[3];
  for (int c = 0; c < 3; ++c) {
    layers[c].weight = l_weights[c];
    layers[c].transform = ozz::make_span(l_poses[c]);
  }
  float l_time = 0.f;
  auto sample_layers = [&](float t) {
    for (int c = 0; c < 3; ++c) {
      oa::SamplingJob job;
      job.animation = l_anims[c].get();
      job.context = l_contexts[c].get();
      job.ratio = std::fmod(t, l_anims[c]->duration()) / l_anims[c]->duration();
      job.output = ozz::make_span(l_poses[c]);
      job.Run();
    }
  };
  // The blend alone blends the poses sampled at 37% of each clip, as rigkit's does.
  sample_layers(0.37f * l_anims[0]->duration());
  auto blend = [&] {
    oa::BlendingJob job;
    job.layers = ozz::make_span(layers);
    job.rest_pose = l_skel->joint_rest_poses();
    job.output = ozz::make_span(l_blended);
    job.Run();
  };
  auto frame = [&] {
    l_time += 1.f / 60.f;
    sample_layers(l_time);
    blend();
    oa::LocalToModelJob ltm;
    ltm.skeleton = l_skel.get();
    ltm.input = ozz::make_span(l_blended);
    ltm.output = ozz::make_span(l_model);
    ltm.Run();
    for (uint32_t j = 0; j < l_n; ++j) l_palette[j] = l_model[j] * inverse_bind[j];
  };

  // Two-bone IK.
  om::Float4x4 ik_start = affine(r), ik_mid = affine(r), ik_end = affine(r);
  float pole[3] = {r.f32(), r.f32(), r.f32()};
  float mid_axis[3] = {r.f32(), r.f32(), r.f32()};
  const uint32_t n_targets = r.u32();
  std::vector<om::SimdFloat4> targets;
  for (uint32_t k = 0; k < n_targets; ++k) {
    float x = r.f32(), y = r.f32(), z = r.f32();
    targets.push_back(om::simd_float4::Load(x, y, z, 0.f));
  }

  // Real meshes, partitioned by influence count.
  struct Part {
    int count = 0;
    std::vector<uint16_t> indices;
    std::vector<float> weights, positions, normals, out_p, out_n;
    const std::vector<om::Float4x4>* palette = nullptr;
  };
  const uint32_t n_meshes = r.u32();
  std::vector<std::vector<om::Float4x4>> real_palettes(n_meshes);
  std::vector<Part> parts;
  for (uint32_t m = 0; m < n_meshes; ++m) {
    const uint32_t mv = r.u32(), mw = r.u32(), mj = r.u32();
    for (uint32_t j = 0; j < mj; ++j) real_palettes[m].push_back(affine(r));
    std::vector<uint16_t> mi = r.u16s(size_t(mv) * mw);
    std::vector<float> mwts = r.floats(size_t(mv) * mw);
    std::vector<float> mp = r.floats(size_t(mv) * 3), mn = r.floats(size_t(mv) * 3);
    std::vector<Part> by_count(mw + 1);
    for (uint32_t v = 0; v < mv; ++v) {
      int k = 0;
      for (uint32_t i = 0; i < mw; ++i) k += mwts[v * mw + i] > 0.f;
      Part& p = by_count[std::max(k, 1)];
      p.count = std::max(k, 1);
      int kept = 0;
      for (uint32_t i = 0; i < mw && kept < p.count; ++i) {
        if (k > 0 && !(mwts[v * mw + i] > 0.f)) continue;
        p.indices.push_back(mi[v * mw + i]);
        p.weights.push_back(mwts[v * mw + i]);
        ++kept;
      }
      for (int c = 0; c < 3; ++c) {
        p.positions.push_back(mp[v * 3 + c]);
        p.normals.push_back(mn[v * 3 + c]);
      }
    }
    for (Part& p : by_count)
      if (p.count > 0) {
        p.palette = &real_palettes[m];
        p.out_p.resize(p.positions.size());
        p.out_n.resize(p.normals.size());
        parts.push_back(std::move(p));
      }
  }
  std::vector<ozz::geometry::SkinningJob> real_jobs;
  for (Part& p : parts) {
    ozz::geometry::SkinningJob job;
    job.vertex_count = int(p.positions.size() / 3);
    job.influences_count = p.count;
    job.joint_matrices = ozz::make_span(*p.palette);
    job.joint_indices = ozz::make_span(p.indices);
    job.joint_indices_stride = sizeof(uint16_t) * p.count;
    if (p.count > 1) {
      // ozz reads count - 1 weights (the last is 1 - their sum).
      job.joint_weights = ozz::make_span(p.weights);
      job.joint_weights_stride = sizeof(float) * p.count;
    }
    job.in_positions = ozz::make_span(p.positions);
    job.in_positions_stride = 3 * sizeof(float);
    job.in_normals = ozz::make_span(p.normals);
    job.in_normals_stride = 3 * sizeof(float);
    job.out_positions = ozz::make_span(p.out_p);
    job.out_positions_stride = 3 * sizeof(float);
    job.out_normals = ozz::make_span(p.out_n);
    job.out_normals_stride = 3 * sizeof(float);
    if (!job.Validate()) {
      std::fprintf(stderr, "harness: SkinningJob of a real mesh part is not valid\n");
      return 1;
    }
    real_jobs.push_back(job);
  }

  std::vector<Timing> t;
  if (want("meshes") && !real_jobs.empty()) {
    t = time_calls(samples, sample_ms, {[&] {
                     for (auto& job : real_jobs) job.Run();
                   }});
    std::printf("skin_real_lbs %.3f %.3f\n", t[0].median, t[0].best);
  }
  if (want("skin")) {
    t = time_calls(samples, sample_ms, {[&] { skin.Run(); }});
    std::printf("skin_lbs %.3f %.3f\n", t[0].median, t[0].best);
  }
  if (want("fk")) {
    t = time_calls(samples, sample_ms, {[&] { fk.Run(); }});
    std::printf("fk %.3f %.3f\n", t[0].median, t[0].best);
  }
  if (want("sampling")) {
    t = time_calls(samples, sample_ms, {sample});
    std::printf("sampling %.3f %.3f\n", t[0].median, t[0].best);
  }
  if (want("layers")) {
    t = time_calls(samples, sample_ms, {blend, frame});
    std::printf("blend %.3f %.3f\n", t[0].median, t[0].best);
    std::printf("frame %.3f %.3f\n", t[1].median, t[1].best);
  }
  // Keeps every output observable.
  sink = om::GetX(fk_out[0].cols[3]) + out_p[0] + out_n[0] + om::GetX(l_palette[0].cols[3]) +
         om::GetX(s_out[0].translation.x);
  if (!want("ik")) return 0;

  std::vector<double> per_target;
  om::SimdQuaternion qs, qm;
  bool reached = false;
  int reached_count = 0;
  for (const auto& target : targets) {
    oa::IKTwoBoneJob job;
    job.target = target;
    job.pole_vector = om::simd_float4::Load(pole[0], pole[1], pole[2], 0.f);
    job.mid_axis = om::simd_float4::Load(mid_axis[0], mid_axis[1], mid_axis[2], 0.f);
    job.start_joint = &ik_start;
    job.mid_joint = &ik_mid;
    job.end_joint = &ik_end;
    job.start_joint_correction = &qs;
    job.mid_joint_correction = &qm;
    job.reached = &reached;
    if (!job.Run()) {
      std::fprintf(stderr, "harness: IKTwoBoneJob is not valid\n");
      return 1;
    }
    reached_count += reached;
    per_target.push_back(mean_call_ns(ik_calls, [&] { job.Run(); }));
    sink = om::GetX(qs.xyzw) + om::GetX(qm.xyzw);
  }
  std::sort(per_target.begin(), per_target.end());
  std::printf("ik_two_bone %.3f %.3f\n", per_target[per_target.size() / 2], per_target[0]);
  std::printf("ik_two_bone_reached %d of %u\n", reached_count, n_targets);
  return 0;
}
