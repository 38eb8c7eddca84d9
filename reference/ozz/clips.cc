// ozz-animation 0.16.0 on the clips of `rigkit bench clip`: each clip optimised by ozz's own
// AnimationOptimizer (its default tolerance unless told otherwise) and built into ozz's runtime
// Animation, its size, its error by ACL's shell metric, and whole-pose sampling timed.
// Written for rigkit; build.sh compiles it against ozz built from its own sources in a
// temporary folder (nothing of ozz is in the project). The clips are rigkit's own, resampled
// uniformly and written by `rigkit_bench::acl::write_workloads` (format:
// crates/rigkit-bench/src/acl.rs; translations in centimetres, converted here to metres, the
// unit ozz's default tolerance assumes), so every side starts from the same samples.
//
//   clips WORKLOADS SAMPLES SAMPLE_MS TOLERANCE_M DISTANCE_M SHELL_M
//
// Per clip: a Skeleton of the clip's parents (SkeletonBuilder), a RawAnimation with one key per
// sample on every track, AnimationOptimizer{TOLERANCE, DISTANCE} (ozz's defaults: 0.001 m at
// 0.1 m, what its gltf2ozz / fbx2ozz tools apply), AnimationBuilder. Optimisation + build is
// timed once. Error: at every sample, SamplingJob at that time, LocalToModelJob on it and on the
// original sample, the largest distance between where the two put the points SHELL along each
// joint's x, y and z axes. Sampling: SamplingJob (context kept) of the whole pose forward at
// 60 Hz through the clip, wrapping, timed as rigkit's `time_calls` times its rows (calls per
// sample calibrated to about SAMPLE_MS, SAMPLES samples, median and best).
// Prints "ozz 0.16.0 BUILD" then per clip:
//   "clip INDEX BYTES MAX_ERROR_CM OPTIMISE_BUILD_NS SAMPLE_MEDIAN_NS SAMPLE_BEST_NS"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "ozz/animation/offline/animation_builder.h"
#include "ozz/animation/offline/animation_optimizer.h"
#include "ozz/animation/offline/raw_animation.h"
#include "ozz/animation/offline/raw_skeleton.h"
#include "ozz/animation/offline/skeleton_builder.h"
#include "ozz/animation/runtime/animation.h"
#include "ozz/animation/runtime/local_to_model_job.h"
#include "ozz/animation/runtime/sampling_job.h"
#include "ozz/animation/runtime/skeleton.h"
#include "ozz/base/maths/simd_math.h"
#include "ozz/base/maths/soa_transform.h"

namespace oa = ozz::animation;
namespace om = ozz::math;

namespace {

struct Reader {
  std::vector<unsigned char> bytes;
  size_t at = 0;
  void need(size_t n) {
    if (at + n > bytes.size()) {
      std::fprintf(stderr, "clips: workload file is truncated\n");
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
  float f32() {
    need(4);
    float v;
    std::memcpy(&v, &bytes[at], 4);
    at += 4;
    return v;
  }
};

struct Trs {
  float t[3], r[4], s[3];
};

struct Clip {
  uint32_t joints = 0, samples = 0;
  float rate = 0;
  std::vector<int32_t> parents;
  std::vector<Trs> trs;  // samples x joints, metres
};

// A skeleton of `parents` (each parent before its child) with rest poses `rest`, and for each
// rigkit joint its index in ozz's (depth-first) order.
ozz::unique_ptr<oa::Skeleton> skeleton(const std::vector<int32_t>& parents, const Trs* rest,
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
    std::fprintf(stderr, "clips: SkeletonBuilder failed\n");
    std::exit(1);
  }
  ozz_index->assign(n, -1);
  for (int k = 0; k < built->num_joints(); ++k)
    (*ozz_index)[std::atoi(built->joint_names()[k] + 1)] = k;
  return built;
}

// A local pose in SoA, joint i of rigkit at lane ozz_index[i].
void soa(const Trs* pose, size_t n, const std::vector<int>& ozz_index,
         std::vector<om::SoaTransform>* out) {
  const size_t soa_n = (n + 3) / 4;
  std::vector<Trs> by_ozz(soa_n * 4, Trs{{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}});
  for (size_t i = 0; i < n; ++i) by_ozz[ozz_index[i]] = pose[i];
  out->resize(soa_n);
  for (size_t k = 0; k < soa_n; ++k) {
    const Trs* p = &by_ozz[4 * k];
    auto load = [&](int which, int c) {
      auto get = [&](int l) {
        return which == 0 ? p[l].t[c] : which == 1 ? p[l].r[c] : p[l].s[c];
      };
      return om::simd_float4::Load(get(0), get(1), get(2), get(3));
    };
    (*out)[k].translation = {load(0, 0), load(0, 1), load(0, 2)};
    (*out)[k].rotation = {load(1, 0), load(1, 1), load(1, 2), load(1, 3)};
    (*out)[k].scale = {load(2, 0), load(2, 1), load(2, 2)};
  }
}

using Clock = std::chrono::steady_clock;

double ns_since(Clock::time_point t) {
  return std::chrono::duration<double, std::nano>(Clock::now() - t).count();
}

volatile float sink;

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr,
                 "usage: %s WORKLOADS SAMPLES SAMPLE_MS TOLERANCE_M DISTANCE_M SHELL_M\n",
                 argv[0]);
    return 2;
  }
  const int samples = std::max(1, std::atoi(argv[2]));
  const double sample_ns = std::max(1.0, std::atof(argv[3])) * 1e6;
  const float tolerance = float(std::atof(argv[4]));
  const float distance = float(std::atof(argv[5]));
  const float shell = float(std::atof(argv[6]));
  if (!(tolerance > 0) || !(distance > 0) || !(shell > 0)) {
    std::fprintf(stderr, "clips: tolerance, distance and shell must be positive\n");
    return 2;
  }
  Reader r;
  if (FILE* f = std::fopen(argv[1], "rb")) {
    unsigned char buf[1 << 16];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) r.bytes.insert(r.bytes.end(), buf, buf + n);
    std::fclose(f);
  } else {
    std::fprintf(stderr, "clips: %s: cannot open\n", argv[1]);
    return 1;
  }
  r.need(8);
  if (std::memcmp(r.bytes.data(), "RKACL001", 8) != 0) {
    std::fprintf(stderr, "clips: %s: not a rigkit clip workload file\n", argv[1]);
    return 1;
  }
  r.at = 8;
  const uint32_t clip_count = r.u32();
  std::vector<Clip> clips(clip_count);
  for (Clip& c : clips) {
    c.joints = r.u32();
    c.samples = r.u32();
    c.rate = r.f32();
    for (uint32_t j = 0; j < c.joints; ++j) c.parents.push_back(static_cast<int32_t>(r.u32()));
    c.trs.resize(size_t(c.samples) * c.joints);
    for (Trs& v : c.trs) {
      for (float& x : v.t) x = r.f32() * 0.01f;  // centimetres -> metres
      for (float& x : v.r) x = r.f32();
      for (float& x : v.s) x = r.f32();
    }
  }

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

  for (uint32_t ci = 0; ci < clip_count; ++ci) {
    const Clip& c = clips[ci];
    const size_t n = c.joints;
    std::vector<int> index;
    auto skel = skeleton(c.parents, c.trs.data(), &index);
    // ozz needs a positive duration: a clip of one sample lasts one sample step.
    const float step = 1.0f / c.rate;
    const float duration = c.samples > 1 ? float(c.samples - 1) / c.rate : step;
    auto time_of = [&](uint32_t s) { return std::min(float(s) / c.rate, duration); };

    oa::offline::RawAnimation raw;
    raw.duration = duration;
    raw.tracks.resize(n);
    for (size_t j = 0; j < n; ++j) {
      auto& track = raw.tracks[index[j]];
      for (uint32_t s = 0; s < c.samples; ++s) {
        const Trs& v = c.trs[size_t(s) * n + j];
        const float t = time_of(s);
        track.translations.push_back({t, om::Float3(v.t[0], v.t[1], v.t[2])});
        track.rotations.push_back({t, om::Quaternion(v.r[0], v.r[1], v.r[2], v.r[3])});
        track.scales.push_back({t, om::Float3(v.s[0], v.s[1], v.s[2])});
      }
    }
    const auto t0 = Clock::now();
    oa::offline::AnimationOptimizer optimizer;
    optimizer.setting = oa::offline::AnimationOptimizer::Setting(tolerance, distance);
    oa::offline::RawAnimation optimised;
    if (!optimizer(raw, *skel, &optimised)) {
      std::fprintf(stderr, "clips: clip %u: AnimationOptimizer failed\n", ci);
      return 1;
    }
    auto anim = oa::offline::AnimationBuilder()(optimised);
    const double build_ns = ns_since(t0);
    if (!anim) {
      std::fprintf(stderr, "clips: clip %u: AnimationBuilder failed\n", ci);
      return 1;
    }

    // Error by the shell metric, in object space, at every sample.
    const size_t soa_n = size_t(skel->num_soa_joints());
    oa::SamplingJob::Context context{int(n)};
    std::vector<om::SoaTransform> local(soa_n), original;
    std::vector<om::Float4x4> ma(n), mb(n);
    const om::SimdFloat4 points[3] = {om::simd_float4::Load(shell, 0, 0, 1),
                                      om::simd_float4::Load(0, shell, 0, 1),
                                      om::simd_float4::Load(0, 0, shell, 1)};
    float worst = 0;
    for (uint32_t s = 0; s < c.samples; ++s) {
      oa::SamplingJob job;
      job.animation = anim.get();
      job.context = &context;
      job.ratio = time_of(s) / duration;
      job.output = ozz::make_span(local);
      if (!job.Run()) {
        std::fprintf(stderr, "clips: clip %u: SamplingJob failed\n", ci);
        return 1;
      }
      soa(&c.trs[size_t(s) * n], n, index, &original);
      oa::LocalToModelJob ltm;
      ltm.skeleton = skel.get();
      ltm.input = ozz::make_span(original);
      ltm.output = ozz::make_span(ma);
      ltm.Run();
      ltm.input = ozz::make_span(local);
      ltm.output = ozz::make_span(mb);
      ltm.Run();
      for (size_t j = 0; j < n; ++j)
        for (const auto& p : points) {
          const om::SimdFloat4 d = om::TransformPoint(ma[j], p) - om::TransformPoint(mb[j], p);
          worst = std::max(worst, om::GetX(om::Length3(d)));
        }
    }

    // Whole-pose sampling forward at 60 Hz, wrapping.
    float t = 0;
    auto call = [&] {
      oa::SamplingJob job;
      job.animation = anim.get();
      job.context = &context;
      job.ratio = t / duration;
      job.output = ozz::make_span(local);
      job.Run();
      t += 1.0f / 60.0f;
      if (t > duration) t = 0;
    };
    long calls = 1;
    for (;;) {
      const auto s0 = Clock::now();
      for (long i = 0; i < calls; ++i) call();
      const double dt = ns_since(s0);
      if (dt >= sample_ns / 4 || calls > (1L << 30)) {
        calls = std::max(1L, long(double(calls) * sample_ns / std::max(dt, 1.0)));
        break;
      }
      calls *= 2;
    }
    std::vector<double> per_call;
    for (int s = 0; s < samples; ++s) {
      const auto s0 = Clock::now();
      for (long i = 0; i < calls; ++i) call();
      per_call.push_back(ns_since(s0) / double(calls));
    }
    std::sort(per_call.begin(), per_call.end());
    sink = om::GetX(local[0].translation.x);
    std::printf("clip %u %zu %.9g %.1f %.2f %.2f\n", ci, anim->size(), worst * 100.0f, build_ns,
                per_call[per_call.size() / 2], per_call[0]);
  }
  return 0;
}
