// The command line's operator new: every block of 16 MB or more in
// transparent huge pages. A big world's stages first-touch gigabytes of fresh
// arrays (the drainage, the water's tables, the scatter's maps): in 4 KB pages
// the kernel took 8 % of the 8,161² build's CPU, most of it in page faults,
// and in 2 MB pages its system time halved. Small blocks come from malloc as
// before. Sanitizer builds keep their own allocator.
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#include <cstdlib>
#include <new>

#include "mesh/huge_pages.h"

namespace {

constexpr std::size_t kBig = 8 * worldsmith::mesh::kHugePage;

void* allocate(std::size_t n) { return n < kBig ? std::malloc(n ? n : 1) : worldsmith::mesh::allocate_huge(n); }

}  // namespace

// new[], the nothrow forms and the sized deletes of libstdc++ call these two.
void* operator new(std::size_t n) {
  for (;;) {
    if (void* p = allocate(n)) return p;
    const std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif
