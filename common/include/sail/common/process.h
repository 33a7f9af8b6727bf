// Process-wide settings every sail-sim executable applies at start-up.
#pragma once

namespace sail {

// Keeps freed memory in the process instead of returning it to the kernel:
// the first touch of a fresh page is expensive in a VM, and Bullet, Mesa and
// LibTorch allocate and free large buffers every step (docs/performance.md
// has the measurements).
void TuneAllocator();

}  // namespace sail
