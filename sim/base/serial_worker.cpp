#include "serial_worker.hpp"

#include <utility>

namespace sim {

SerialWorker::SerialWorker(size_t capacity, AfterError policy, std::function<void()> at_exit)
    : cap_(capacity ? capacity : 1), policy_(policy), at_exit_(std::move(at_exit)), th_([this] { run(); }) {}

SerialWorker::~SerialWorker() {
  {
    std::lock_guard<std::mutex> l(m_);
    stop_ = true;
  }
  cv_.notify_all();
  th_.join();
}

void SerialWorker::rethrow_locked() {
  if (!err_) return;
  if (policy_ == AfterError::ReportOnce) std::rethrow_exception(std::exchange(err_, nullptr));
  std::rethrow_exception(err_);
}

void SerialWorker::push(std::function<void()> job) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return q_.size() < cap_ || err_; });
  rethrow_locked();
  q_.push_back(std::move(job));
  cv_.notify_all();
}

void SerialWorker::finish() {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return (q_.empty() && !busy_) || err_; });
  rethrow_locked();
}

void SerialWorker::drop() {
  std::lock_guard<std::mutex> l(m_);
  q_.clear();
  cv_.notify_all();
}

void SerialWorker::run() {
  std::unique_lock<std::mutex> l(m_);
  while (true) {
    cv_.wait(l, [&] { return stop_ || !q_.empty(); });
    if (q_.empty()) break;  // stop requested and nothing left
    std::function<void()> job = std::move(q_.front());
    q_.pop_front();
    busy_ = true;
    cv_.notify_all();
    l.unlock();
    std::exception_ptr e;
    try {
      job();
    } catch (...) { e = std::current_exception(); }
    job = nullptr;  // what it captured goes now, not with the next job
    l.lock();
    busy_ = false;
    if (e) {
      if (!err_) err_ = e;
      q_.clear();
    }
    cv_.notify_all();
  }
  l.unlock();
  if (at_exit_) at_exit_();
}

}  // namespace sim
