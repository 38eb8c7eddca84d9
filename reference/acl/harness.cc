// ACL 2.1.0 (the Animation Compression Library) timed on the clips of `rigkit bench clip`.
// Written for rigkit; build.sh compiles it against ACL's headers exported into a temporary
// folder (nothing of ACL is in the project). The clips are rigkit's own, resampled uniformly
// and written by `rigkit_bench::acl::write_workloads` (format: crates/rigkit-bench/src/acl.rs),
// so both sides compress the same samples.
//
//   harness WORKLOADS COMPRESSIONS SAMPLES SAMPLE_MS
//
// Per clip: ACL's default settings (get_default_compression_settings: automatic level,
// quatf_drop_w_variable / vector3f_variable, loop optimisation, trivial keyframe stripping),
// the qvvf error metric, every joint's precision 0.01 and shell distance 3 (ACL's defaults; the
// file is in centimetres). Compression is timed COMPRESSIONS times (median); decompression
// (seek + decompress_tracks of the whole pose, forward at 60 Hz through the clip, wrapping) is
// timed as rigkit's `time_calls` times its rows: calls per sample calibrated to about SAMPLE_MS,
// SAMPLES samples, median and best.
// Prints "acl 2.1.0" then per clip:
//   "clip INDEX BYTES MAX_ERROR_CM COMPRESS_NS DECOMPRESS_MEDIAN_NS DECOMPRESS_BEST_NS"
#include <acl/compression/compress.h>
#include <acl/compression/track_array.h>
#include <acl/compression/track_error.h>
#include <acl/compression/transform_error_metrics.h>
#include <acl/core/ansi_allocator.h>
#include <acl/decompression/decompress.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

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
  float f32() {
    need(4);
    float v;
    std::memcpy(&v, &bytes[at], 4);
    at += 4;
    return v;
  }
};

struct Clip {
  uint32_t joints = 0, samples = 0;
  float rate = 0;
  std::vector<int32_t> parents;
  std::vector<float> trs;  // samples x joints x (T3 R4 S3), centimetres
};

double now_ns() {
  return std::chrono::duration<double, std::nano>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Writes the decompressed pose into a buffer (kept so that the work is not optimised away).
struct PoseWriter : public acl::track_writer {
  std::vector<rtm::qvvf>* pose;
  explicit PoseWriter(std::vector<rtm::qvvf>* p) : pose(p) {}
  void RTM_SIMD_CALL write_rotation(uint32_t i, rtm::quatf_arg0 r) { (*pose)[i].rotation = r; }
  void RTM_SIMD_CALL write_translation(uint32_t i, rtm::vector4f_arg0 t) {
    (*pose)[i].translation = t;
  }
  void RTM_SIMD_CALL write_scale(uint32_t i, rtm::vector4f_arg0 s) { (*pose)[i].scale = s; }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: harness WORKLOADS COMPRESSIONS SAMPLES SAMPLE_MS\n");
    return 2;
  }
  const int compressions = std::max(1, std::atoi(argv[2]));
  const int samples = std::max(1, std::atoi(argv[3]));
  const double sample_ns = std::max(1, std::atoi(argv[4])) * 1e6;
  Reader r;
  {
    FILE* f = std::fopen(argv[1], "rb");
    if (!f) {
      std::fprintf(stderr, "harness: cannot open %s\n", argv[1]);
      return 1;
    }
    unsigned char buf[65536];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) r.bytes.insert(r.bytes.end(), buf, buf + n);
    std::fclose(f);
  }
  r.need(8);
  if (std::memcmp(r.bytes.data(), "RKACL001", 8) != 0) {
    std::fprintf(stderr, "harness: %s is not a rigkit ACL workload\n", argv[1]);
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
    c.trs.resize(size_t(c.samples) * c.joints * 10);
    for (float& x : c.trs) x = r.f32();
  }

  std::printf("acl 2.1.0\n");
  acl::ansi_allocator allocator;
  for (uint32_t ci = 0; ci < clip_count; ++ci) {
    const Clip& c = clips[ci];
    acl::track_array_qvvf tracks(allocator, c.joints);
    for (uint32_t j = 0; j < c.joints; ++j) {
      acl::track_desc_transformf desc;
      desc.output_index = j;
      desc.parent_index = c.parents[j] < 0 ? acl::k_invalid_track_index : uint32_t(c.parents[j]);
      desc.precision = 0.01F;
      desc.shell_distance = 3.0F;
      acl::track_qvvf track = acl::track_qvvf::make_reserve(desc, allocator, c.samples, c.rate);
      for (uint32_t s = 0; s < c.samples; ++s) {
        const float* v = &c.trs[(size_t(s) * c.joints + j) * 10];
        track[s] = rtm::qvv_set(rtm::quat_set(v[3], v[4], v[5], v[6]),
                                rtm::vector_set(v[0], v[1], v[2]),
                                rtm::vector_set(v[7], v[8], v[9]));
      }
      tracks[j] = std::move(track);
    }
    acl::compression_settings settings = acl::get_default_compression_settings();
    acl::qvvf_transform_error_metric metric;
    settings.error_metric = &metric;

    std::vector<double> times;
    acl::compressed_tracks* out = nullptr;
    for (int k = 0; k < compressions; ++k) {
      if (out) allocator.deallocate(out, out->get_size());
      out = nullptr;
      acl::output_stats stats;
      const double t0 = now_ns();
      acl::error_result res = acl::compress_track_list(allocator, tracks, settings, out, stats);
      times.push_back(now_ns() - t0);
      if (res.any()) {
        std::fprintf(stderr, "harness: clip %u: ACL: %s\n", ci, res.c_str());
        return 1;
      }
    }
    std::sort(times.begin(), times.end());
    const double compress_ns = times[times.size() / 2];

    acl::decompression_context<acl::default_transform_decompression_settings> context;
    context.initialize(*out);
    const acl::track_error err = acl::calculate_compression_error(allocator, tracks, context, metric);

    std::vector<rtm::qvvf> pose(c.joints);
    PoseWriter writer(&pose);
    const float duration = c.samples > 1 ? float(c.samples - 1) / c.rate : 0.0F;
    float t = 0.0F;
    auto call = [&]() {
      context.seek(t, acl::sample_rounding_policy::none);
      context.decompress_tracks(writer);
      t += 1.0F / 60.0F;
      if (t > duration) t = 0.0F;
    };
    // Calibrate calls per sample to about SAMPLE_MS.
    long calls = 1;
    for (;;) {
      const double t0 = now_ns();
      for (long i = 0; i < calls; ++i) call();
      const double dt = now_ns() - t0;
      if (dt >= sample_ns / 4 || calls > (1L << 30)) {
        calls = std::max(1L, long(double(calls) * sample_ns / std::max(dt, 1.0)));
        break;
      }
      calls *= 2;
    }
    std::vector<double> per_call;
    for (int s = 0; s < samples; ++s) {
      const double t0 = now_ns();
      for (long i = 0; i < calls; ++i) call();
      per_call.push_back((now_ns() - t0) / double(calls));
    }
    std::sort(per_call.begin(), per_call.end());
    float sink = 0.0F;
    for (const rtm::qvvf& q : pose) sink += rtm::vector_get_x(q.translation);
    std::printf("clip %u %u %.9g %.1f %.2f %.2f\n", ci, out->get_size(), err.error, compress_ns,
                per_call[per_call.size() / 2], per_call[0]);
    if (sink != sink) std::fprintf(stderr, "nan\n");
    allocator.deallocate(out, out->get_size());
  }
  return 0;
}
