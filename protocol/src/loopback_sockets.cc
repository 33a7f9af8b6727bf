#include "sail/protocol/loopback_sockets.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "sail/common/check.h"

namespace sail::protocol {
namespace {

// The text without its XML comments (a commented-out interface is none).
std::string WithoutComments(const std::string& xml) {
  std::string out;
  size_t at = 0;
  while (at < xml.size()) {
    const size_t open = xml.find("<!--", at);
    if (open == std::string::npos) break;
    out.append(xml, at, open - at);
    const size_t close = xml.find("-->", open + 4);
    at = close == std::string::npos ? xml.size() : close + 3;
  }
  if (at < xml.size()) out.append(xml, at, std::string::npos);
  return out;
}

int Port(const sockaddr_storage& a) {
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in&>(a).sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6&>(a).sin6_port);
  return 0;
}

// "ip:port" of a bound socket address, for messages.
std::string Describe(const sockaddr_storage& a) {
  char text[INET6_ADDRSTRLEN] = "?";
  if (a.ss_family == AF_INET)
    ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in&>(a).sin_addr, text, sizeof text);
  else if (a.ss_family == AF_INET6)
    ::inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6&>(a).sin6_addr, text, sizeof text);
  return std::string(text) + ":" + std::to_string(Port(a));
}

// The value of attribute `attribute` of each `<element ...>` tag in `text`
// (nullopt where the tag has none), in order.
std::vector<std::optional<std::string>> AttributeOfEach(const std::string& text,
                                                        const std::string& element,
                                                        const std::string& attribute) {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::vector<std::optional<std::string>> values;
  const std::string open = "<" + element;
  for (size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    // The name must end here: "<NetworkInterfaceAddress" is not "<NetworkInterface".
    const size_t after = at + open.size();
    if (after >= text.size() ||
        !(is_space(text[after]) || text[after] == '/' || text[after] == '>'))
      continue;
    const size_t end = text.find('>', after);
    const std::string tag = text.substr(after, end == std::string::npos ? end : end - after);
    std::optional<std::string> value;
    for (size_t name = tag.find(attribute); name != std::string::npos && !value;
         name = tag.find(attribute, name + 1)) {
      if (name == 0 || !is_space(tag[name - 1])) continue;
      size_t i = name + attribute.size();
      while (i < tag.size() && is_space(tag[i])) ++i;
      if (i >= tag.size() || tag[i] != '=') continue;
      ++i;
      while (i < tag.size() && is_space(tag[i])) ++i;
      if (i >= tag.size() || (tag[i] != '"' && tag[i] != '\'')) continue;
      const size_t close = tag.find(tag[i], i + 1);
      if (close == std::string::npos) continue;
      value = tag.substr(i + 1, close - i - 1);
    }
    values.push_back(value);
  }
  return values;
}

bool IsWildcard(const sockaddr_storage& a) {
  if (a.ss_family == AF_INET)
    return reinterpret_cast<const sockaddr_in&>(a).sin_addr.s_addr == htonl(INADDR_ANY);
  if (a.ss_family == AF_INET6)
    return IN6_IS_ADDR_UNSPECIFIED(&reinterpret_cast<const sockaddr_in6&>(a).sin6_addr);
  return false;
}

}  // namespace

bool ConfigIsLoopbackOnly(const std::string& xml) {
  const std::string text = WithoutComments(xml);
  // The deprecated single-interface element picks by address or name; read
  // conservatively as not loopback-only.
  if (text.find("<NetworkInterfaceAddress") != std::string::npos) return false;
  // Sections for particular domains: which apply depends on the domain.
  for (const auto& id : AttributeOfEach(text, "Domain", "Id"))
    if (id && *id != "any") return false;
  const std::vector<std::optional<std::string>> names =
      AttributeOfEach(text, "NetworkInterface", "name");
  return !names.empty() && std::all_of(names.begin(), names.end(),
                                       [](const auto& name) { return name && *name == "lo"; });
}

std::vector<UdpSocketId> UdpSocketsOfThisProcess() {
  std::vector<UdpSocketId> sockets;
  DIR* dir = ::opendir("/proc/self/fd");
  SAIL_THROW_UNLESS(dir != nullptr, "cannot list /proc/self/fd: " << std::strerror(errno));
  const int own = ::dirfd(dir);
  while (const dirent* entry = ::readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || fd == own) continue;
    struct stat st;
    if (::fstat(static_cast<int>(fd), &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
    int type = 0, family = 0;
    socklen_t len = sizeof type;
    if (::getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &len) != 0) continue;
    len = sizeof family;
    if (::getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_DOMAIN, &family, &len) != 0) continue;
    if (type != SOCK_DGRAM || (family != AF_INET && family != AF_INET6)) continue;
    sockets.push_back({static_cast<int>(fd), st.st_ino});
  }
  ::closedir(dir);
  return sockets;
}

std::string BoundDevice(int fd) {
  char name[IFNAMSIZ + 1] = {};
  socklen_t len = IFNAMSIZ;
  if (::getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, name, &len) != 0) return "";
  return std::string(name, strnlen(name, IFNAMSIZ));
}

int BindNewUdpSocketsToLoopback(const std::vector<UdpSocketId>& before, int first_port,
                                int last_port) {
  int bound = 0;
  for (const UdpSocketId& s : UdpSocketsOfThisProcess()) {
    if (std::find(before.begin(), before.end(), s) != before.end()) continue;
    sockaddr_storage address{};
    socklen_t len = sizeof address;
    if (::getsockname(s.fd, reinterpret_cast<sockaddr*>(&address), &len) != 0) continue;
    const int port = Port(address);
    if (!IsWildcard(address) || port < first_port || port > last_port) continue;
    if (!BoundDevice(s.fd).empty()) continue;
    const char lo[] = "lo";
    const int rc = ::setsockopt(s.fd, SOL_SOCKET, SO_BINDTODEVICE, lo, sizeof lo);
    if (rc != 0 && errno == EBADF) continue;  // closed since it was listed
    SAIL_THROW_UNLESS(rc == 0,
                      "DDS: cannot bind the receive socket "
                          << Describe(address)
                          << " to the loopback device (SO_BINDTODEVICE: " << std::strerror(errno)
                          << "); a loopback-only configuration needs Linux 5.7 or later, "
                             "or CAP_NET_RAW");
    ++bound;
  }
  return bound;
}

}  // namespace sail::protocol
