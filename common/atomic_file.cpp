#include "common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/error.h"

namespace aam25d {
namespace fs = std::filesystem;

namespace {

std::string temporaryPathFor(const std::string& path) {
  fs::path target(path);
  std::random_device rd;
  std::string tag = std::to_string(::getpid()) + "-" + std::to_string(rd() % 1000000);
  // Keep the extension last so that writers that choose a format by extension still work.
  fs::path tmp = target.parent_path() /
                 ("." + target.stem().string() + ".tmp-" + tag + target.extension().string());
  return tmp.string();
}

void syncFile(const std::string& tmp, const std::string& path) {
  int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0)
    throw Error(path, std::string("cannot reopen temporary file: ") + std::strerror(errno));
  int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw Error(path, std::string("cannot flush to disk: ") + std::strerror(errno));
}

// The temporaries being written, for the interrupt handler: fixed slots of plain characters, a
// slot's path complete before `used` is set, so the handler only reads finished strings.
constexpr int kSlots = 8;
constexpr size_t kMaxPath = 4096;
struct TemporarySlot {
  std::atomic<bool> used{false};
  char path[kMaxPath];
};
TemporarySlot g_slots[kSlots];
std::atomic<bool> g_slot_taken[kSlots];

int registerTemporary(const std::string& tmp) {
  if (tmp.size() >= kMaxPath) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_slot_taken[i].compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_slots[i].path, tmp.c_str(), tmp.size() + 1);
    g_slots[i].used.store(true);
    return i;
  }
  return -1;  // more concurrent writes than slots: that one is not cleaned on interrupt
}

void unregisterTemporary(int slot) {
  if (slot < 0) return;
  g_slots[slot].used.store(false);
  g_slot_taken[slot].store(false);
}

// deferInterrupts(): the first signal is kept here for throwIfInterrupted().
std::atomic<bool> g_defer{false};
std::atomic<int> g_deferred_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

void onInterrupt(int sig) {
  int none = 0;
  if (g_defer.load() && g_deferred_signal.compare_exchange_strong(none, sig)) return;
  for (int i = 0; i < kSlots; ++i)
    if (g_slots[i].used.load()) ::unlink(g_slots[i].path);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void commit(const std::string& tmp, const std::string& path) {
  syncFile(tmp, path);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw Error(path, "cannot move the finished file into place: " + ec.message());
}

}  // namespace

void writePathAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write) {
  fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent))
    throw Error(path, "the output folder does not exist");
  const std::string tmp = temporaryPathFor(path);
  const int slot = registerTemporary(tmp);
  try {
    write(tmp);
    if (!fs::exists(tmp)) throw Error(path, "the writer produced no output");
    commit(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    unregisterTemporary(slot);
    throw;
  }
  unregisterTemporary(slot);
}

void removeTemporariesOnInterrupt() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // nohup
    struct sigaction sa {};
    sa.sa_handler = onInterrupt;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, nullptr);
  }
}

void deferInterrupts() { g_defer.store(true); }

void throwIfInterrupted() {
  if (const int sig = g_deferred_signal.load()) throw Interrupted{sig};
}

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  writePathAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path, std::string("cannot create output file: ") + std::strerror(errno));
    write(out);
    out.flush();
    if (!out) throw Error(path, "write failed (disk full or not writable?)");
    out.close();
    if (out.fail()) throw Error(path, "write failed while closing (disk full?)");
  });
}

}  // namespace aam25d
