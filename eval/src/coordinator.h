// The coordinator of an evaluation's remote workers (inside sail_eval; the
// worker side is ServeEvaluations in sail/eval/remote.h).
#pragma once

#include <map>
#include <string>

#include "job_queue.h"
#include "sail/eval/runner.h"

namespace sail::eval::detail {

// Discovers the workers announcing themselves on c.eval_domain and hands
// each one episode of `queue` at a time until the queue is finished. A
// worker unheard for c.worker_timeout_s is lost: its episode goes back to
// the queue (to run on another worker, local or remote). A worker's error
// fails the evaluation with the worker's name and message. Any failure of
// its own goes to queue->Fail. `digests` holds the digest (CheckpointDigest)
// of every checkpoint the queue's episodes need, by "<task>_<source>" (the
// checkpoints of ResultSettings), as each job names them to its worker.
void CoordinateRemoteWorkers(const EvalConfig& c, const std::map<std::string, std::string>& digests,
                             JobQueue* queue);

}  // namespace sail::eval::detail
