// Peak resident memory of this process, for reports.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

namespace primrecon {

// The process's resident-memory high-water mark so far (MB): VmHWM from /proc/self/status, else
// ru_maxrss. VmHWM first: ru_maxrss survives exec, so a process started by a large parent (a Python
// benchmark driver) would report the parent's size at fork.
double peak_resident_memory_mb();

}  // namespace primrecon
