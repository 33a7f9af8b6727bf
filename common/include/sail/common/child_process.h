// A child process with its output in a log file: how `sail eval` and
// `sail demo` run their servers, and how the integration tests run the
// server and helper clients as real processes talking over DDS.
#pragma once

#include <sys/types.h>

#include <functional>
#include <string>
#include <vector>

namespace sail {

class ChildProcess {
 public:
  // Starts `argv` (argv[0] a path) with stdout and stderr sent to
  // `log_path`; started() tells whether it could be spawned and exec'd.
  // The child gets SIGTERM when the thread that constructed this object
  // ends, even by SIGKILL of the whole process (Linux PR_SET_PDEATHSIG): keep
  // the object on the thread that made it.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);
  // Ends the process if it still runs: SIGTERM, then SIGKILL after 5 s.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  bool running();
  // Waits up to timeout_s for the process to end; true if it did.
  bool Wait(double timeout_s);
  void Signal(int sig);
  // The exit code once it ended normally, else -1.
  int exit_code() const;
  // Everything it wrote so far.
  std::string log() const;
  // Waits up to timeout_s for `text` to appear in the log; false once the
  // timeout passed or the process ended without writing it.
  bool WaitForLog(const std::string& text, double timeout_s);
  const std::string& log_path() const { return log_path_; }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
  std::string log_path_;
};

// How RunIsolated's child ended.
struct IsolatedRun {
  // kCrashed: a signal, or an exit code `work` cannot give (a sanitizer's).
  enum class End { kReturned, kThrew, kCrashed, kTimedOut, kNotStarted };
  End end = End::kNotStarted;
  int signal = 0;     // the signal that ended it (0 when it exited)
  int exit_code = 0;  // its exit code (when it exited)
  std::string error;  // what `work` threw (kThrew), at most 4 kB of it
};

// Runs `work` in a forked copy of this process and waits up to timeout_s
// (then kills it); what `work` throws comes back as IsolatedRun::error. For readers of untrusted
// files inside third-party libraries that can crash on malformed input, such as LibTorch's
// TorchScript parser: a crash there ends the child, and the caller turns it
// into an error. The child ends with _exit, so nothing of it (atexit
// handlers, destructors, buffered output) reaches this process. Only the
// calling thread exists in the child: `work` must not need the others.
IsolatedRun RunIsolated(const std::function<void()>& work, double timeout_s);

// Runs `read` (a third-party reader of an untrusted file) with RunIsolated
// and turns how it ended into errors: "<subject> crashed <reader> (signal N,
// in a child process): <verdict>", the same for a read still running after
// timeout_s, and what `read` threw there as it was (so a refused file is
// never read again in this process). Returns when the child read the file
// (or could not be started).
void ReadInChildFirst(const std::function<void()>& read, const std::string& subject,
                      const std::string& reader, const std::string& verdict, double timeout_s);

// This executable's path (/proc/self/exe), to start siblings of the same build.
std::string SelfExecutable();

// The path of the executable `name` in a directory of PATH, else in
// /usr/bin (where Debian puts it), or "" when neither has it.
std::string FindExecutable(const std::string& name);

}  // namespace sail
