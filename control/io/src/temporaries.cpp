#include "lfsim/io/temporaries.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <climits>
#include <cstring>

namespace lfsim::io {
namespace {

// A slot is claimed (kBusy) while its path is copied in and becomes kListed only when
// the copy is complete, so that a handler never reads a half-written path.
enum : int { kFree = 0, kBusy = 1, kListed = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
static_assert(std::atomic<int>::is_always_lock_free, "the handler reads the slots without locks");

// Constant-initialised: no guard variable a handler could wait on.
constinit std::array<Slot, 256> g_slots{};

std::array<Slot, 256>& slots() { return g_slots; }

}  // namespace

TemporaryRegistration::TemporaryRegistration(const std::filesystem::path& path) {
  const std::string& s = path.native();
  if (s.size() >= PATH_MAX) return;
  auto& table = slots();
  for (int i = 0; i < static_cast<int>(table.size()); ++i) {
    int expected = kFree;
    if (!table[static_cast<std::size_t>(i)].state.compare_exchange_strong(expected, kBusy)) continue;
    Slot& slot = table[static_cast<std::size_t>(i)];
    std::memcpy(slot.path, s.c_str(), s.size() + 1);
    slot.state.store(kListed);
    slot_ = i;
    return;
  }
}

TemporaryRegistration& TemporaryRegistration::operator=(TemporaryRegistration&& other) noexcept {
  if (this != &other) {
    release();
    slot_ = other.slot_;
    other.slot_ = -1;
  }
  return *this;
}

void TemporaryRegistration::release() noexcept {
  if (slot_ < 0) return;
  slots()[static_cast<std::size_t>(slot_)].state.store(kFree);
  slot_ = -1;
}

void remove_listed_temporaries() noexcept {
  for (Slot& slot : slots())
    if (slot.state.load() == kListed) ::unlink(slot.path);
}

}  // namespace lfsim::io
