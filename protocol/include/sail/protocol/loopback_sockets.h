// Keeping a loopback-only DDS domain on loopback in fact, not only in what it
// sends.
//
// Cyclone 0.10 binds its discovery and unicast receive sockets to the
// wildcard address whatever the configuration says (`NetworkInterface
// name="lo"` chooses only the addresses it advertises and sends from), so
// datagrams from every interface of the host reach its RTPS parser. For a
// domain whose configuration names loopback only, the participant binds
// those sockets to the loopback device (SO_BINDTODEVICE "lo"): the kernel
// then delivers them only what arrives on `lo`, and a datagram from another
// interface finds no socket (UDP NoPorts, ICMP port unreachable). `ss` shows
// such a socket as `0.0.0.0%lo:7410`. Linux only; unprivileged processes may
// bind an unbound socket to a device since Linux 5.7.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace sail::protocol {

// Whether a Cyclone XML configuration keeps the domain on loopback: it names
// at least one `<NetworkInterface name="...">` and every one it names is
// `lo`. Comma-separated configuration fragments (as dds_create_domain takes
// them) are read together. A configuration that picks interfaces otherwise
// (by address, by autodetermine, or none at all), or has a section for a
// particular domain (`<Domain Id="3">`: which sections apply would depend
// on the domain), is not loopback-only.
bool ConfigIsLoopbackOnly(const std::string& xml);

// One UDP socket of this process: its file descriptor and its inode (the
// pair tells a socket apart from a later one that reuses the descriptor).
struct UdpSocketId {
  int fd = -1;
  ino_t inode = 0;
  bool operator==(const UdpSocketId& o) const { return fd == o.fd && inode == o.inode; }
};

// This process's IPv4 and IPv6 UDP sockets (from /proc/self/fd).
std::vector<UdpSocketId> UdpSocketsOfThisProcess();

// Binds to the loopback device every UDP socket of this process that is not
// in `before`, is bound to the wildcard address (0.0.0.0 or ::) on a port in
// [first_port, last_port] (a DDS domain's RTPS ports) and to no device yet;
// sockets bound to a loopback address are left as they are (the kernel
// delivers nothing from other interfaces to them), and a socket closed
// meanwhile is skipped. Returns how many it bound. Throws, naming the socket
// and the error, where the kernel refuses (before Linux 5.7 an unprivileged
// process may not bind a socket to a device).
int BindNewUdpSocketsToLoopback(const std::vector<UdpSocketId>& before, int first_port,
                                int last_port);

// The device a socket is bound to ("" for none), for tests and diagnostics.
std::string BoundDevice(int fd);

}  // namespace sail::protocol
