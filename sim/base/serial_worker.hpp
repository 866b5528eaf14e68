// One thread that runs jobs in the order they were pushed, so writing or drawing goes on while the
// caller steps. Invariants: at most `capacity` jobs wait (push blocks beyond); a job's exception
// reaches the caller through the next push() or finish() and drops the jobs queued behind it;
// with AfterError::Refuse (a file writer) every later push and finish rethrows it, with
// AfterError::ReportOnce (a service) it is rethrown once and the worker goes on. The destructor
// runs the jobs still queued (drop() first to discard them), then `at_exit`, on the worker thread.
#pragma once
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace sim {

class SerialWorker {
 public:
  enum class AfterError { Refuse, ReportOnce };
  explicit SerialWorker(size_t capacity, AfterError policy = AfterError::Refuse, std::function<void()> at_exit = {});
  ~SerialWorker();
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;
  void push(std::function<void()> job);
  void finish();  // returns when every accepted job has run
  void drop();    // discards the jobs not yet started

 private:
  void run();
  void rethrow_locked();
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> q_;
  size_t cap_;
  AfterError policy_;
  std::function<void()> at_exit_;
  bool stop_ = false, busy_ = false;
  std::exception_ptr err_;
  std::thread th_;  // last: started once the members above exist
};

}  // namespace sim
