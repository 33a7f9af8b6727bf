#include "sail/protocol/shared_memory.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"

namespace sail::protocol {
namespace {

// iceoryx 2.0 on Linux: RouDi's IPC channel is a UNIX datagram socket named
// after the runtime "roudi" under the socket prefix /tmp/.
constexpr const char* kRouDiSocket = "/tmp/roudi";

}  // namespace

bool RouDiRunning() {
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, kRouDiSocket, sizeof address.sun_path - 1);
  // A datagram socket connects only to a bound peer: a socket file left by a
  // RouDi that died refuses (ECONNREFUSED).
  const bool up = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  ::close(fd);
  return up;
}

RouDiDaemon::RouDiDaemon(const std::string& log_path) {
  if (RouDiRunning()) return;
  const std::string exe = FindExecutable("iox-roudi");
  SAIL_THROW_UNLESS(!exe.empty(),
                    "DDS shared memory needs the iceoryx RouDi daemon, and iox-roudi is not on "
                    "PATH (Debian: apt-get install iceoryx; scripts/install-deps.sh installs it)");
  process_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{exe, "--config-file", DataPath("protocol/config/iceoryx-roudi.toml"),
                               "--log-level", "warning"},
      log_path);
  SAIL_THROW_UNLESS(process_->started(), "cannot start '" << exe << "'");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!RouDiRunning()) {
    SAIL_THROW_UNLESS(process_->running() && std::chrono::steady_clock::now() < deadline,
                      "iox-roudi did not come up within 10 s ("
                          << (process_->running() ? "still starting" : "it ended") << "); its log ("
                          << log_path << "):\n"
                          << process_->log());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

RouDiDaemon::~RouDiDaemon() = default;  // ChildProcess: SIGTERM, then SIGKILL after 5 s

int RouDiDaemon::pid() const { return process_ ? static_cast<int>(process_->pid()) : 0; }

}  // namespace sail::protocol
