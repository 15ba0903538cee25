// The hard cases: inputs on which voxel traversals break (axis-aligned and diagonal
// directions, ties of |components|, zero, negative-zero and denormal components, huge integer
// directions, the 48 mirrored cases, degenerate and very long volumes, rays through corners and
// along faces, origins far from the volume, a lone voxel in a corner), run through every
// registered kernel with a fixed list of invariants, and the float DDA measured against an exact
// reference (harness/verify/exact_traversal.hpp). One runner serves the ctest suite
// (tests/hard_cases_test.cpp, floating-point traps on) and `drc hardcases`, which writes
// results/hard_cases.md (exception flags tested instead of trapped, so a failure is a table
// entry, not a dead process).
//
// configs/hard_cases.json (every key below is read; any other key is an error with its JSON path):
//   description            string, copied into the results
//   screen                 default screen width (pixels) of every view; odd puts a ray on the axis
//   threshold              a voxel is object iff value >= threshold
//   grain                  grain of the 2-thread run (small, so tiles really split)
//   far_origin_distance    how far far-origin rays start behind the screen, in voxels
//   cases[]:
//     name, proves         unique identifier ([A-Za-z0-9_]); what the case demonstrates
//     dims                 [X, Y, Z]
//     volume               {"kind": "empty" | "full" | "random" (fill, seed) | "voxel" (at:
//     [x,y,z])
//                          | "corners" (corners: [[bx,by,bz], ...], one view set per corner, the
//                          voxel at b_i ? n_i - 1 : 0 the only object)}
//     directions           [[dx,dy,dz] | {"signed_permutations": [a,b,c]} (every distinct
//                          signed permutation of the magnitudes)]
//     mirror48             [m0,m1,m2], m0 >= m1, m2: the 48 placements and sign flips of
//                          direction and content (the mirror invariant, see run_hard_case)
//     setup_limit          [{"major_axis": i, "sign": +-1, "minor": [a, b]}]: the FR set-up
//                          bound max|d| (X + 2Y + 2Z + 4) < 2^62 at both sides: w_max, the largest
//                          accepted |d_major|, runs every invariant, w_max + 1 must be refused.
//                          A minor entry is an integer or "w-K" / "-w+K" (relative to w_max).
//     refused              [{"direction": [..], "space": "rays" | "pixels" (optional: only that
//                          index space refuses; the other one runs the view), "message":
//                          substring}]
//     rays                 [{"label", "origin": [x,y,z], "direction": [x,y,z]}]: explicit real rays
//                          replayed through every kernel with a trace hook (KernelInfo::trace) in
//                          its own scalar type; -0.0 and denormals are written as JSON numbers
//     far_origin           true: every traced ray is also replayed from far_origin_distance behind
//     screen               overrides the default screen width
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "harness/core/kernel.hpp"
#include "harness/verify/exact_traversal.hpp"

namespace drc {

struct HardVolumeSpec {
  std::string kind = "random";  // empty | full | random | voxel | corners
  double fill = 0.1;
  std::uint64_t seed = 1;
  IVec3 at{};                               // voxel
  std::vector<std::array<int, 3>> corners;  // corners: end per axis (0: index 0, 1: n - 1)
};

struct HardRay {
  std::string label;
  Vec3 origin{}, direction{};
};

struct HardRefusal {
  IVec3 direction{};
  std::optional<IndexSpace> space;  // only kernels of this space must refuse
  std::string message;              // a substring of the refusal
};

struct HardSetupLimit {
  int major_axis = 0;
  int sign = 1;
  std::array<std::int64_t, 2> minor{};  // absolute values, or offsets from w_max
  std::array<bool, 2> relative{};       // minor[i] means sign_i * (w_max - offset)
  std::array<int, 2> relative_sign{1, 1};
};

struct HardCase {
  std::string name, proves;
  Dims dims{};
  HardVolumeSpec volume;
  std::vector<IVec3> directions;
  std::optional<std::array<std::int64_t, 3>> mirror48;
  std::vector<HardSetupLimit> setup_limits;
  std::vector<HardRefusal> refusals;
  std::vector<HardRay> rays;
  bool far_origin = false;
  int screen = 0;
};

struct HardCaseConfig {
  std::string description;
  int screen = 9;
  double threshold = 128;
  std::int64_t grain = 2;
  double far_origin_distance = 1048576;
  std::vector<HardCase> cases;
};

/// Throws ConfigError (harness/experiment/config.hpp) naming the JSON path of a bad or unread key.
HardCaseConfig parse_hard_cases(const nlohmann::json& j);
HardCaseConfig load_hard_cases(const std::string& path);

/// The largest |d_major| the FR set-up accepts on these dims with that major axis:
/// floor((2^62 - 1) / (X + 2Y + 2Z + 4)).
std::int64_t setup_limit_w(const Dims& dims, int major_axis);

/// One view of a case: a volume and an integer direction (and its mirror48 placement).
struct HardView {
  std::string label;
  std::shared_ptr<const Volume> volume;
  IVec3 direction{};
  std::optional<IndexSpace> only_space;  // the other space refuses this direction
  int mirror_placement = -1, mirror_signs = 0;
};
std::vector<HardView> expand_views(const HardCase& c);

enum class Invariant {
  finite,        // no NaN or Inf in RayImage, ScreenImage, traces
  bounds,        // every visit inside the volume (with ASan: no read outside it)
  steps,         // termination within the stated bound
  threads,       // threads 1 and 2 give bit-identical images and counters
  fp,            // no FE_INVALID, FE_DIVBYZERO or FE_OVERFLOW raised by the kernel or image stages
  replay,        // pixels: verify_pixels (replay == frame, sound walk); rays: timed == verify path
  exactly_once,  // FR: verify_fr in both modes (visit-all exactly once, first-hit front set)
  full_scan,     // FR: ray image and ray counters == full_scan's, bit for bit
  mirror,        // FR: each of the 48 mirrored cases is the mapped canonical image, exactly
  refusal,       // set-up refusals happen, with their message, and nothing else is refused
};
inline constexpr int kInvariantCount = 10;
const char* invariant_name(Invariant i);
/// What the invariant demands, one line (the legend of results/hard_cases.md).
const char* invariant_meaning(Invariant i);

struct InvariantResult {
  bool applicable = false;
  std::uint64_t checked = 0, failed = 0;
  std::string first_failure;  // replayable: kernel, case, view, dims, direction, mode, ray/pixel
};

/// The DDA against the exact reference over one set of rays: against the exact line of the
/// kernel's own (rounded) inputs, and against the intended ray (the harness's double origin and
/// direction, before the kernel rounds them and before a far origin was moved back).
struct TraversalFigures {
  TraversalMismatch own, intended;
};

struct KernelCaseResult {
  std::string kernel, case_name;
  std::array<InvariantResult, kInvariantCount> invariants{};
  std::uint64_t views = 0;
  bool traversal = false;  // the kernel's trace is a 6-connected walk (compared exactly)
  std::optional<TraversalFigures> near, far, explicit_rays, explicit_far;
  InvariantResult& at(Invariant i) { return invariants[static_cast<std::size_t>(i)]; }
  const InvariantResult& at(Invariant i) const { return invariants[static_cast<std::size_t>(i)]; }
  bool ok() const;
};

/// How floating-point exceptions are checked around kernel calls: trapped (feenableexcept, a
/// violation kills the process with SIGFPE after printing what ran), or by testing the flags
/// afterwards (recorded as an fp failure). Trap mode also traps in oneTBB workers of the 2-thread
/// run (an observer on its task_arena enables the traps in every thread that enters); flags mode
/// checks the single-thread runs only (the 2-thread run must then be bit-identical to them).
enum class FpMode { trap, flags };

/// Every invariant of `kernel` on every view, ray and refusal of `c`.
KernelCaseResult run_hard_case(const HardCaseConfig& config, const HardCase& c,
                               const KernelInfo& kernel, FpMode mode);

/// results/hard_cases.md: the legend, the cases, the invariant table, the DDA figures.
std::string hard_cases_markdown(const HardCaseConfig& config,
                                const std::vector<KernelCaseResult>& results,
                                const std::string& command);

/// The exceptions the suite traps.
int trapped_fp_exceptions();
/// Runs `body` in a 2-thread oneTBB arena (under ThreadLimit(2)). In trap mode the calling thread
/// traps, and an observer on the arena enables the traps in every thread that enters it (oneTBB
/// workers keep their own floating-point environment) and disables them when it leaves.
void run_two_threads(FpMode mode, const std::function<void()>& body);
/// Enables (or, with false, disables) the traps in the calling thread (flags are cleared first).
/// Installs, once, a SIGFPE handler that prints the current breadcrumb before dying.
void enable_fp_traps(bool on);
/// What is running now (printed by the SIGFPE handler).
void set_fp_breadcrumb(const std::string& what);

/// How the harness library itself was compiled: __FAST_MATH__ defined, and the flags string.
bool harness_built_with_fast_math();
const char* harness_compile_flags();

}  // namespace drc
