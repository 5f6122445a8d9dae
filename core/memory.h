// This process's memory as Linux accounts it (/proc/self/status): the resident size now and
// its peak, for render stats and benchmarks. 0 where the kernel does not say (not Linux).
#pragma once

#include <cstddef>

namespace dermis {

size_t residentBytes();     // VmRSS
size_t peakResidentBytes(); // VmHWM: the peak since the start, or since resetPeakResident()
// Sets the peak back to the resident size now (where the kernel allows it).
void resetPeakResident();

} // namespace dermis
