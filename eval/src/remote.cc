// Remote workers and their coordinator over the evaluation channel
// (topics::EvalWorkers/EvalJobs/EvalResults).
//
// Jobs and results are latched (reliable, transient-local, last one per
// key): a job published before the worker's reader was discovered still
// reaches it, and a worker that hears a latched job again skips it by its
// id. Keys are (worker, coordinator), so several coordinators may share
// workers and several workers answer one coordinator without replacing
// each other's samples.
#include "sail/eval/remote.h"

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "coordinator.h"
#include "sail/client/method.h"
#include "sail/common/check.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/topics.h"
#include "worker.h"

namespace sail::eval {
namespace {

using Clock = std::chrono::steady_clock;
namespace topics = protocol::topics;

constexpr double kHeartbeatPeriodS = 0.5;
constexpr double kPollS = 0.2;

protocol::DdsConfig ChannelConfig(int domain, const std::string& xml,
                                  const std::string& security_dir) {
  protocol::DdsConfig d;
  d.domain_id = domain;
  d.config_file = xml;
  d.security_dir = security_dir;
  return d;
}

std::string ChannelName(int domain, const std::string& security_dir) {
  return "DDS domain " + std::to_string(domain) +
         (security_dir.empty() ? " (open)" : " (secured, keys " + security_dir + ")");
}

std::string HostName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) return "localhost";
  return host;
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The job's episode, the evaluation settings it depends on, and the digest
// of each checkpoint it needs by action source.
nlohmann::json JobSpec(const EvalConfig& c, const detail::Job& j,
                       const std::map<std::string, std::string>& digests) {
  return {{"task", j.task},         {"method", j.method},
          {"scenario", j.scenario}, {"trial", j.trial},
          {"tasks", c.tasks},       {"speed", c.speed},
          {"delay_s", c.delay_s},   {"first_seed", c.first_seed},
          {"checkpoints", digests}, {"protocol", ToJson(c.protocol, c.guidance)}};
}

// ---------------------------------------------------------------- worker

// One worker's episodes: a detail::Worker per evaluation setting (a job of
// another evaluation starts a new server/client pair).
class JobRunner {
 public:
  explicit JobRunner(const WorkerConfig& c) : c_(c) {}

  // The record of the job's episode as a results line; throws sail::Error
  // (a checkpoint that differs from the coordinator's, a bad spec, a failed
  // episode).
  std::string Run(const std::string& spec_json) {
    nlohmann::json s;
    detail::Job job;
    EvalConfig e;
    try {
      s = nlohmann::json::parse(spec_json);
      job = {s.at("task"), s.at("method"), s.at("scenario"), s.at("trial")};
      e.tasks = s.at("tasks").get<std::vector<std::string>>();
      e.speed = s.at("speed");
      e.delay_s = s.at("delay_s");
      e.first_seed = s.at("first_seed");
      if (s.contains("protocol")) e.protocol = ProtocolFromJson(s.at("protocol"), &e.guidance);
    } catch (const nlohmann::json::exception& ex) {
      SAIL_THROW("not a job specification (" << ex.what() << ")");
    }
    e.policies_dir = c_.policies_dir;
    e.server_executable = c_.server_executable;
    e.log_dir = c_.log_dir;
    e.first_domain = c_.first_domain;
    e.robot_security_dir = c_.robot_security_dir;
    e.connect_timeout_s = c_.connect_timeout_s;
    e.server_spin_wait_us = c_.server_spin_wait_us;
    e.transport = Transport::kDds;
    CheckDigests(e, job.task, s.value("checkpoints", nlohmann::json::object()));
    const std::string setting =
        nlohmann::json{s["tasks"], s["speed"], s["delay_s"], s["first_seed"], s["protocol"]}.dump();
    if (!worker_ || setting != setting_) {
      worker_.reset();
      worker_ = std::make_unique<detail::Worker>(e, 0);
      setting_ = setting;
    }
    try {
      return ToJsonLine(worker_->Run(job));
    } catch (...) {
      worker_.reset();  // the next job starts from a fresh server/client pair
      throw;
    }
  }

 private:
  // Every checkpoint the job names (by action source) must be here and
  // hold the same bytes.
  static void CheckDigests(const EvalConfig& e, const std::string& task,
                           const nlohmann::json& wanted) {
    for (const auto& [source, digest] : wanted.items()) {
      const std::string dir = CheckpointFor(e, task, source);
      const std::string mine = CheckpointDigest(dir);
      SAIL_THROW_UNLESS(mine == digest.get<std::string>(),
                        "checkpoint " << dir << " differs from the coordinator's " << task << "_"
                                      << source << " (digest " << mine << ", coordinator's "
                                      << digest.get<std::string>()
                                      << "); give both hosts the same checkpoints");
    }
  }

  WorkerConfig c_;
  std::unique_ptr<detail::Worker> worker_;
  std::string setting_;
};

}  // namespace

std::string DefaultPeerName() { return HostName() + "/" + std::to_string(::getpid()); }

std::string CheckpointDigest(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& f : std::filesystem::directory_iterator(dir, ec))
    if (f.is_regular_file()) files.push_back(f.path());
  SAIL_THROW_UNLESS(!ec, "checkpoint directory " << dir << " cannot be read: " << ec.message());
  std::sort(files.begin(), files.end());
  uint64_t h = 1469598103934665603ull;
  const auto mix = [&h](const char* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(p[i])) * 1099511628211ull;
  };
  std::vector<char> buffer(1 << 16);
  for (const auto& path : files) {
    const std::string name = path.filename().string();
    mix(name.c_str(), name.size() + 1);
    std::ifstream in(path, std::ios::binary);
    SAIL_THROW_UNLESS(in, "cannot read " << path.string());
    while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0)
      mix(buffer.data(), static_cast<size_t>(in.gcount()));
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

int ServeEvaluations(const WorkerConfig& c, const std::function<bool()>& stop,
                     const WorkerLog& log) {
  const std::string name = c.name.empty() ? DefaultPeerName() : c.name;
  protocol::Participant p(ChannelConfig(c.eval_domain, c.dds_config, c.security_dir));
  protocol::Publisher<protocol::EvalWorkerMsg> announce(p, topics::EvalWorkers(),
                                                        protocol::Qos::kSensor);
  protocol::Subscriber<protocol::EvalJobMsg> jobs(p, topics::EvalJobs(), protocol::Qos::kLatched);
  protocol::Publisher<protocol::EvalResultMsg> results(p, topics::EvalResults(),
                                                       protocol::Qos::kLatched);
  const auto say = [&](const std::string& line) {
    if (log) log(line);
  };

  // Announcements, from their own thread so that a long episode never
  // looks like a lost worker.
  std::atomic<bool> busy{false}, done{false};
  std::atomic<uint64_t> jobs_done{0};
  std::thread heartbeat([&] {
    protocol::EvalWorkerMsg m{name, HostName(), 0, false, 0};
    while (!done) {
      ++m.heartbeat;
      m.busy = busy;
      m.jobs_done = jobs_done;
      try {
        announce.Publish(m);
      } catch (const Error& e) {
        say(std::string("announcement failed: ") + e.what());
      }
      for (int k = 0; k < 10 && !done; ++k)
        std::this_thread::sleep_for(std::chrono::duration<double>(kHeartbeatPeriodS / 10));
    }
  });
  // Joined however this function ends (before what it uses goes).
  struct StopHeartbeat {
    std::atomic<bool>& done;
    std::thread& thread;
    ~StopHeartbeat() {
      done = true;
      thread.join();
    }
  } stop_heartbeat{done, heartbeat};
  say("worker '" + name + "' on " + ChannelName(c.eval_domain, c.security_dir) +
      ", waiting for jobs");

  // Jobs addressed to this worker, each once (a latched job is heard again
  // after a coordinator's restart: skipped by its id).
  JobRunner runner(c);
  std::map<std::string, uint64_t> last_job;  // coordinator -> newest job id run
  int ran = 0;
  std::vector<protocol::EvalJobMsg> inbox;
  while (!stop() && (c.max_jobs <= 0 || ran < c.max_jobs)) {
    inbox.clear();
    if (jobs.Wait(kPollS)) jobs.Take(&inbox);
    for (const protocol::EvalJobMsg& j : inbox) {
      if (j.worker != name) continue;
      auto seen = last_job.find(j.coordinator);
      if (seen != last_job.end() && j.job_id <= seen->second) continue;
      last_job[j.coordinator] = j.job_id;
      busy = true;
      say("job " + std::to_string(j.job_id) + " of " + j.coordinator + ": " + j.spec_json);
      protocol::EvalResultMsg r{j.coordinator, name, j.job_id, false, "", ""};
      try {
        r.record_json = runner.Run(j.spec_json);
        r.ok = true;
      } catch (const std::exception& e) {
        r.error = e.what();
      }
      results.Publish(r);
      busy = false;
      ++jobs_done;
      ++ran;
      say("job " + std::to_string(j.job_id) +
          (r.ok ? " done: " + r.record_json : " failed: " + r.error));
      if (c.max_jobs > 0 && ran >= c.max_jobs) break;
    }
  }
  return ran;
}

// ---------------------------------------------------------------- coordinator

namespace detail {
namespace {

struct RemoteWorker {
  Clock::time_point last_heard;
  bool assigned = false;
  uint64_t job_id = 0;
};

}  // namespace

void CoordinateRemoteWorkers(const EvalConfig& c, const std::map<std::string, std::string>& digests,
                             JobQueue* queue) {
  try {
    // Unique per evaluation: workers skip job ids they already ran per coordinator.
    const std::string me =
        DefaultPeerName() + "/" + std::to_string(Clock::now().time_since_epoch().count());
    protocol::Participant p(ChannelConfig(c.eval_domain, c.eval_dds_config, c.eval_security_dir));
    protocol::Subscriber<protocol::EvalWorkerMsg> announcements(p, topics::EvalWorkers(),
                                                                protocol::Qos::kSensor);
    protocol::Publisher<protocol::EvalJobMsg> jobs(p, topics::EvalJobs(), protocol::Qos::kLatched);
    protocol::Subscriber<protocol::EvalResultMsg> results(p, topics::EvalResults(),
                                                          protocol::Qos::kLatched);
    protocol::WaitSet waitset(p);
    waitset.Attach(announcements);
    waitset.Attach(results);
    std::fprintf(stderr,
                 "eval: coordinator %s hands episodes to workers on %s (start "
                 "'sail worker --eval-domain %d%s' on any host)\n",
                 me.c_str(), ChannelName(c.eval_domain, c.eval_security_dir).c_str(), c.eval_domain,
                 c.eval_security_dir.empty() ? "" : " --eval-security <its keys>");

    std::map<std::string, RemoteWorker> workers;
    std::map<uint64_t, Job> in_flight;
    uint64_t next_id = 1;
    std::vector<protocol::EvalWorkerMsg> heard;
    std::vector<protocol::EvalResultMsg> answers;
    while (!queue->finished()) {
      waitset.Wait(kPollS);

      // Who is there.
      heard.clear();
      announcements.Take(&heard);
      for (const auto& a : heard) {
        auto [it, fresh] = workers.try_emplace(a.worker);
        it->second.last_heard = Clock::now();
        if (fresh) std::fprintf(stderr, "eval: worker '%s' joined\n", a.worker.c_str());
      }

      // What they finished.
      answers.clear();
      results.Take(&answers);
      for (const auto& r : answers) {
        if (r.coordinator != me) continue;
        const auto f = in_flight.find(r.job_id);
        if (f == in_flight.end()) continue;  // of a worker given up on: ran elsewhere
        const Job job = f->second;
        in_flight.erase(f);
        if (auto w = workers.find(r.worker); w != workers.end()) w->second.assigned = false;
        if (!r.ok)
          SAIL_THROW("eval: worker '" << r.worker << "' could not run " << job.task << " "
                                      << job.method << " scenario " << job.scenario << " trial "
                                      << job.trial << ": " << r.error);
        const EpisodeRecord e = FromJsonLine(r.record_json);
        SAIL_THROW_UNLESS(KeyOf(e) == KeyOf(job),
                          "eval: worker '" << r.worker << "' answered job " << r.job_id
                                           << " with another episode: " << r.record_json);
        queue->Done(e);
      }

      // Who is gone: their episode runs elsewhere.
      for (auto w = workers.begin(); w != workers.end();) {
        if (SecondsSince(w->second.last_heard) <= c.worker_timeout_s) {
          ++w;
          continue;
        }
        std::fprintf(stderr, "eval: worker '%s' unheard for %.0f s: lost%s\n", w->first.c_str(),
                     c.worker_timeout_s, w->second.assigned ? "; its episode runs again" : "");
        if (w->second.assigned) {
          queue->Return(in_flight.at(w->second.job_id));
          in_flight.erase(w->second.job_id);
        }
        w = workers.erase(w);
      }

      // One episode for each idle worker.
      for (auto& [name, w] : workers) {
        if (w.assigned) continue;
        Job j;
        if (!queue->TryNext(&j)) break;
        std::map<std::string, std::string> needed;  // action source -> digest
        for (const std::string& source : CheckpointSources(j.method, c.speed))
          needed[source] = digests.at(CheckpointName(j.task, source));
        const uint64_t id = next_id++;
        jobs.Publish({name, me, id, JobSpec(c, j, needed).dump()});
        w.assigned = true;
        w.job_id = id;
        in_flight[id] = j;
      }
    }
  } catch (...) {
    queue->Fail(std::current_exception());
  }
}

}  // namespace detail
}  // namespace sail::eval
