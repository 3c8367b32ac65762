// What the CPU is fast at, for kernels that can read their data more than
// one way (the result is the same either way; only the time differs).
#pragma once

namespace catmull::detail {

// True where a vector gather costs about as much as a few loads: Intel x86
// cores that the Gather Data Sampling mitigation's microcode does not slow
// (/sys/devices/system/cpu/vulnerabilities/gather_data_sampling does not
// say "Mitigation"). False elsewhere, and wherever that is not known (AMD
// cores, measured slower at gathers than at a load and a lane permutation;
// no sysfs entry). Worked out once.
bool fast_gathers();

}  // namespace catmull::detail
