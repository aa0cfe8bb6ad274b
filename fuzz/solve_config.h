// The options of one run of the solve harness, from a number (solve_fuzzer.cc).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include "groundcal/closed_form.h"
#include "groundcal/refine.h"

namespace groundcal::fuzz {

// Refine's iterations per run: enough to move far from the seed, few enough for speed.
constexpr int kMaxIterations = 10;

// The top-level key that carries the configuration in an input (an `x-` key: the dataset
// reader allows and ignores it).
constexpr char kConfigKey[] = "\"x-fuzz-config\"";

// Bits of the configuration number.
enum ConfigBit : unsigned {
  kMount = 1u << 0,            // RefineModel::kMount (else kPerFrame)
  kCovariance = 1u << 1,       // RefineOptions::covariance
  kLossShift = 2,              // two bits: trivial, huber, cauchy, soft_l1
  kEstimateOffsets = 1u << 4,  // RefineOptions::estimate_offsets
  kFreeIntrinsics = 1u << 5,   // fx, fy, cx, cy free
  kTemporal = 1u << 6,         // temporal priors on every component (frames with `time`)
  kRigidBody = 1u << 7,        // mount model: body pitch, roll, heave held (sigma 0)
  kRejectOutliers = 1u << 8,   // ClosedFormOptions::reject_outliers
  kMultiSetBest = 1u << 9,     // ClosedFormOptions::multi_set = kBest
  kAllBits = (1u << 10) - 1,
};

struct SolveConfig {
  unsigned bits = 0;
  ClosedFormOptions closed_form;
  RefineOptions refine;
};

inline SolveConfig MakeSolveConfig(unsigned bits) {
  SolveConfig c;
  c.bits = bits & kAllBits;
  c.closed_form.reject_outliers = (bits & kRejectOutliers) != 0;
  c.closed_form.multi_set = (bits & kMultiSetBest) != 0 ? MultiSetMode::kBest : MultiSetMode::kAll;
  RefineOptions& r = c.refine;
  r.model = (bits & kMount) != 0 ? RefineModel::kMount : RefineModel::kPerFrame;
  r.covariance = (bits & kCovariance) != 0;
  static constexpr LossType kLosses[] = {LossType::kTrivial, LossType::kHuber, LossType::kCauchy,
                                         LossType::kSoftL1};
  r.loss = kLosses[(bits >> kLossShift) & 3u];
  r.estimate_offsets = (bits & kEstimateOffsets) != 0;
  r.free_fx = r.free_fy = r.free_cx = r.free_cy = (bits & kFreeIntrinsics) != 0;
  if ((bits & kTemporal) != 0) r.temporal_sigma = {1.0, 1.0, 1.0, 0.1, 0.1};
  if ((bits & kRigidBody) != 0) r.body_pitch_sigma = r.body_roll_sigma = r.body_heave_sigma = 0.0;
  r.max_iterations = kMaxIterations;
  r.threads = 1;
  return c;
}

// The value of `"x-fuzz-config": N` in `text` (the first occurrence), else an FNV-1a hash of
// the text, so that byte-mutated inputs still spread over the configurations.
inline SolveConfig SolveConfigOf(const std::string& text) {
  const std::size_t key = text.find(kConfigKey);
  if (key != std::string::npos) {
    std::size_t at = key + sizeof(kConfigKey) - 1;
    while (at < text.size() && (text[at] == ' ' || text[at] == ':')) ++at;
    unsigned value = 0;
    bool digits = false;
    while (at < text.size() && text[at] >= '0' && text[at] <= '9') {
      value = value * 10u + static_cast<unsigned>(text[at] - '0');
      ++at;
      digits = true;
    }
    if (digits) return MakeSolveConfig(value);
  }
  std::uint32_t hash = 2166136261u;
  for (const char ch : text) {
    hash = (hash ^ static_cast<unsigned char>(ch)) * 16777619u;
  }
  return MakeSolveConfig(hash);
}

}  // namespace groundcal::fuzz
