#include "service/lab_backend.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace mecanum::service {
namespace {

// Bytes queued for the vehicle beyond this are dropped (the link is down or
// far slower than the loop; the vehicle link notices the missing replies).
constexpr std::size_t kMaxOutbox = 4096;
constexpr std::size_t kMaxInbox = 16384;

}  // namespace

Result<std::unique_ptr<LabBackend>> LabBackend::create(const LabConfig& cfg) {
  using R = Result<std::unique_ptr<LabBackend>>;
  auto client = io::TrackerClient::connect(cfg.tracker_url);
  if (!client) return R::fail("tracker: " + client.error());
  return R::ok(std::unique_ptr<LabBackend>(new LabBackend(cfg, std::move(client).take())));
}

LabBackend::LabBackend(const LabConfig& cfg, std::unique_ptr<io::TrackerClient> client)
    : cfg_(cfg), t0_(std::chrono::steady_clock::now()), link_(cfg.serial, cfg.baud) {
  poller_ =
      std::make_unique<io::TrackerPoller>(std::move(client), cfg.body_distance, cfg.body_tolerance,
                                          cfg.poll_rate_hz, [this] { return now(); });
  serial_thread_ = std::thread([this] { serial_loop(); });
}

LabBackend::~LabBackend() {
  running_ = false;
  wake_.notify_all();
  if (serial_thread_.joinable()) serial_thread_.join();
  poller_->stop();
}

double LabBackend::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

bool LabBackend::wait_until(double t, const std::atomic<bool>& stop) {
  using namespace std::chrono;
  const auto due = t0_ + duration_cast<steady_clock::duration>(duration<double>(t));
  while (!stop) {
    const auto left = due - steady_clock::now();
    if (left <= steady_clock::duration::zero()) return true;
    std::this_thread::sleep_for(std::min<steady_clock::duration>(left, milliseconds(20)));
  }
  return false;
}

std::optional<TrackerReading> LabBackend::tracker() {
  const auto s = poller_->latest();
  if (!s || s->t_receive <= last_sample_) return std::nullopt;
  last_sample_ = s->t_receive;
  TrackerReading r;
  r.t_receive = s->t_receive;
  if (s->body) {
    r.kind = TrackerReading::Kind::kPose;
    r.body = s->body->pose;
    r.round_trip_ms = s->body->round_trip_ms;
  } else {
    r.kind = s->error_kind == io::TrackerError::kGarbage ? TrackerReading::Kind::kGarbage
                                                         : TrackerReading::Kind::kDropout;
    r.message = s->error;
  }
  return r;
}

void LabBackend::send(const std::string& bytes) {
  {
    std::lock_guard lock(mutex_);
    if (outbox_.size() + bytes.size() <= kMaxOutbox) outbox_ += bytes;
  }
  wake_.notify_one();
}

std::string LabBackend::receive() {
  std::lock_guard lock(mutex_);
  std::string out;
  out.swap(inbox_);
  return out;
}

void LabBackend::serial_loop() {
  while (running_) {
    std::string out;
    {
      std::unique_lock lock(mutex_);
      // Wake for bytes to send, or every 2 ms to read what arrived.
      wake_.wait_for(lock, std::chrono::milliseconds(2),
                     [this] { return !outbox_.empty() || !running_; });
      out.swap(outbox_);
    }
    if (!out.empty()) link_.send_raw(out);
    std::string in = link_.read_raw();
    connected_ = link_.connected();
    if (!in.empty()) {
      std::lock_guard lock(mutex_);
      if (inbox_.size() + in.size() <= kMaxInbox) inbox_ += in;
    }
  }
}

std::string LabBackend::describe() const {
  return fmt::format("lab: tracker {} (body {} mm), vehicle on {} at {} baud", cfg_.tracker_url,
                     cfg_.body_distance, cfg_.serial, cfg_.baud);
}

}  // namespace mecanum::service
