#pragma once
// Keeps glibc from returning llvmpipe's per-frame scratch memory to the kernel.
//
// llvmpipe bins every frame into freshly malloc'ed blocks (megabytes for a 20k-triangle model)
// and frees them when the frame is done. glibc trims the top of the heap past 128 KB and serves
// large blocks with mmap, so the next frame page-faults all of it back in: measured here, 4-5x the
// frame time. Raising the trim and mmap thresholds keeps that memory mapped and reused.

#include <string>

namespace gridlight::detail {

// True for Mesa's CPU rasterisers (llvmpipe, softpipe), where the tuning pays off.
bool is_software_renderer(const std::string& gl_renderer);

// Process-wide, once: up to 64 MB of freed heap stays mapped; blocks under 32 MB come from the
// heap. A no-op where the C library is not glibc.
void keep_freed_heap_mapped();

}  // namespace gridlight::detail
