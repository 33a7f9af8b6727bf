#include "sail/common/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>

#include "sail/common/check.h"

extern char** environ;

namespace sail {

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& log_path)
    : log_path_(log_path) {
  // Everything the child needs is prepared before fork: between fork and
  // exec it may only make async-signal-safe calls.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  // A close-on-exec pipe tells the parent whether exec failed (it carries
  // errno) or succeeded (it closes with nothing written).
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0) return;
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Ended with the thread that started it, so a killed `sail eval` leaves
    // no servers behind; the parent may already be gone by now.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    const int log = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (log >= 0) {
      ::dup2(log, 1);
      ::dup2(log, 2);
      if (log > 2) ::close(log);
    }
    ::execve(args[0], args.data(), environ);
    const int err = errno;
    ssize_t ignored = ::write(report[1], &err, sizeof err);
    (void)ignored;
    ::_exit(127);
  }
  ::close(report[1]);
  if (pid < 0) {
    ::close(report[0]);
    return;
  }
  int err = 0;
  ssize_t n;
  do {
    n = ::read(report[0], &err, sizeof err);
  } while (n < 0 && errno == EINTR);
  ::close(report[0]);
  pid_ = pid;
  if (n > 0) {
    // exec failed: reap the child and report not started.
    ::waitpid(pid, &status_, 0);
    reaped_ = true;
    pid_ = -1;
  }
}

ChildProcess::~ChildProcess() {
  if (running()) {
    kill(pid_, SIGTERM);
    Wait(5.0);
  }
  if (running()) kill(pid_, SIGKILL);
  if (pid_ > 0 && !reaped_) waitpid(pid_, &status_, 0);
}

bool ChildProcess::running() {
  if (pid_ <= 0 || reaped_) return false;
  if (waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  return !reaped_;
}

bool ChildProcess::Wait(double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  while (running()) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

bool ChildProcess::WaitForLog(const std::string& text, double timeout_s) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    // Checked once more after the process ended: it may have written last.
    const bool alive = running();
    if (log().find(text) != std::string::npos) return true;
    if (!alive) return false;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void ChildProcess::Signal(int sig) {
  if (running()) kill(pid_, sig);
}

int ChildProcess::exit_code() const { return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1; }

std::string ChildProcess::log() const {
  FILE* f = std::fopen(log_path_.c_str(), "r");
  if (!f) return "";
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  return text;
}

std::string SelfExecutable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

std::string FindExecutable(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(std::string(path ? path : "") + ":/usr/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::filesystem::path candidate = std::filesystem::path(dir) / name;
    if (!dir.empty() && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

// The child's exit code when `work` threw; unlike 1 (a sanitizer's report)
// nothing else in this project exits with it.
constexpr int kIsolatedThrew = 97;

IsolatedRun RunIsolated(const std::function<void()>& work, double timeout_s) {
  IsolatedRun run;
  // The child writes what it threw here (at most kMaxError bytes, well
  // within a pipe's buffer, so the write never blocks).
  constexpr size_t kMaxError = 4096;
  int error_pipe[2];
  if (::pipe2(error_pipe, O_CLOEXEC) != 0) return run;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(error_pipe[0]);
    ::close(error_pipe[1]);
    return run;
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    ::close(error_pipe[0]);
    std::string error;
    try {
      work();
      ::_exit(0);
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "an exception that is not a std::exception";
    }
    const ssize_t unused = ::write(error_pipe[1], error.data(), std::min(error.size(), kMaxError));
    (void)unused;
    ::_exit(kIsolatedThrew);
  }
  ::close(error_pipe[1]);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      ::close(error_pipe[0]);
      return run;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ::close(error_pipe[0]);
      run.end = IsolatedRun::End::kTimedOut;
      return run;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  char buffer[kMaxError];
  ssize_t n = 0;
  while ((n = ::read(error_pipe[0], buffer, sizeof buffer)) > 0)
    run.error.append(buffer, static_cast<size_t>(n));
  ::close(error_pipe[0]);
  if (WIFSIGNALED(status)) {
    run.end = IsolatedRun::End::kCrashed;
    run.signal = WTERMSIG(status);
    return run;
  }
  run.exit_code = WEXITSTATUS(status);
  run.end = run.exit_code == 0                ? IsolatedRun::End::kReturned
            : run.exit_code == kIsolatedThrew ? IsolatedRun::End::kThrew
                                              : IsolatedRun::End::kCrashed;
  return run;
}

void ReadInChildFirst(const std::function<void()>& read, const std::string& subject,
                      const std::string& reader, const std::string& verdict, double timeout_s) {
  const IsolatedRun run = RunIsolated(read, timeout_s);
  SAIL_THROW_UNLESS(run.end != IsolatedRun::End::kCrashed,
                    subject << " crashed " << reader << " ("
                            << (run.signal != 0 ? "signal " + std::to_string(run.signal)
                                                : "exit code " + std::to_string(run.exit_code))
                            << ", in a child process): " << verdict);
  SAIL_THROW_UNLESS(run.end != IsolatedRun::End::kTimedOut,
                    subject << ": " << reader << " did not finish within " << timeout_s
                            << " s (in a child process): " << verdict);
  if (run.end == IsolatedRun::End::kThrew) throw Error(run.error);
}

}  // namespace sail
