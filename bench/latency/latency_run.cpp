#include "bench/latency/latency_run.hpp"

#include <unistd.h>

#include <algorithm>
#include <memory>

#include <boost/asio.hpp>

namespace roomcast::bench::latency {

namespace net = boost::asio;
using namespace std::chrono_literals;

namespace {

spread spread_of(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  spread s;
  s.samples = samples.size();
  s.p50 = percentile(samples, 0.50);
  s.p99 = percentile(samples, 0.99);
  s.max = samples.empty() ? 0 : samples.back();
  return s;
}

// The mean and the least of `fps`; 0 and 0 when it is empty.
std::pair<double, double> mean_and_min(const std::vector<double>& fps) {
  if (fps.empty()) return {0, 0};
  double sum = 0;
  for (double f : fps) sum += f;
  return {sum / double(fps.size()), *std::min_element(fps.begin(), fps.end())};
}

void append(std::vector<double>& to, const std::vector<double>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

// The clients of one run and its timeline: join, warm up, measure, (with edits)
// let the last edits arrive, close.
class run {
 public:
  run(const run_plan& plan, const run_config& base, pid_t server_pid)
      : cfg_(base), server_pid_(server_pid), timer_(ioc_), group_(ioc_) {
    cfg_.width = plan.width;
    cfg_.height = plan.height;
    result_.plan = plan;
    for (int i = 0; i < plan.clients; ++i) {
      clients_.push_back(
          std::make_unique<latency_client>(ioc_, cfg_, phase_, i, plan.clients, edit() ? &edits_ : nullptr));
      group_.add(*clients_.back());
    }
  }

  run_result go(double warmup_s, double seconds_s) {
    group_.start();
    group_.when_ready(
        15s, [this, warmup_s, seconds_s] { warm_up(warmup_s, seconds_s); },
        [this](std::string why) { result_.failures.push_back(std::move(why)); });
    ioc_.run();
    result_.seconds = phase_.measure_end > phase_.measure_start
                          ? seconds_between(phase_.measure_start, phase_.measure_end)
                          : 0;
    sum_clients();
    if (edit() && result_.seconds > 0) sum_edits();
    if (cfg_.ssim_every > 0 && !clients_.empty()) compare_frames();
    return std::move(result_);
  }

 private:
  bool edit() const { return cfg_.scenario == scenario_kind::edit; }

  // The editor moves the model through the warm-up too, so that the measured
  // seconds start in the steady state.
  void warm_up(double warmup_s, double seconds_s) {
    edits_.editing = edit();
    for (auto& c : clients_) c->start_edits();
    call_after(timer_, seconds_of(warmup_s), [this, seconds_s] { measure(seconds_s); });
  }

  void measure(double seconds_s) {
    phase_.measuring = true;
    phase_.measure_start = clock_type::now();
    cpu_.start(server_pid_);
    call_after(timer_, seconds_of(seconds_s), [this] { stop_measuring(); });
  }

  void stop_measuring() {
    phase_.measuring = false;
    phase_.measure_end = clock_type::now();
    result_.cpu = cpu_.stop(seconds_between(phase_.measure_start, phase_.measure_end));
    if (!edit()) return group_.close_all();
    // The last edits of the measured seconds still need their frames: stop
    // editing, then give the viewers a second to see them.
    edits_.editing = false;
    call_after(timer_, 1s, [this] { group_.close_all(); });
  }

  // What every client measured.
  void sum_clients() {
    std::vector<double> all, fps, answers;
    frame_totals frames;
    for (std::size_t i = 0; i < clients_.size(); ++i) {
      const auto& c = *clients_[i];
      const auto& s = c.stats();
      const std::string who = "client " + std::to_string(i) + ": ";
      append(all, s.latencies_ms);
      append(answers, s.answer_bytes);
      if (result_.seconds > 0) fps.push_back(double(s.frames.frames) / result_.seconds);
      frames += s.frames;
      result_.timeouts += s.timeouts;
      result_.server_errors += s.server_errors;
      for (const auto& n : c.notes()) result_.notes.push_back(who + n);
      if (!c.failure_text().empty())
        result_.failures.push_back(who + c.failure_text() + (c.ready() ? "" : " (before its first frame)"));
      else if (!c.ready())
        result_.failures.push_back(who + "never got welcome and a frame");
    }
    result_.latency = spread_of(std::move(all));
    if (!answers.empty()) {
      const spread a = spread_of(std::move(answers));
      result_.notes.push_back("the frames that answered an input: p50 " + fmt("%.1f", a.p50 / 1000) +
                              " kB, p99 " + fmt("%.1f", a.p99 / 1000) + " kB");
    }
    std::tie(result_.fps_mean, result_.fps_min) = mean_and_min(fps);
    result_.render_ms = frames.render_ms();
    result_.encode_ms = frames.encode_ms();
    result_.kib_per_frame = frames.kib_per_frame();
    if (cfg_.format == "auto" && frames.frames)
      result_.notes.push_back(fmt("%.0f%% of the frames H.264 (the server's pick)",
                                  100.0 * double(frames.h264_frames) / double(frames.frames)));
    if (result_.seconds > 0 && !clients_.empty())
      result_.mbit_s = double(frames.bytes) * 8 / 1e6 / result_.seconds / double(clients_.size());
  }

  // --ssim, after the clients closed, so the render costs the run nothing.
  void compare_frames() {
    try {
      result_.quality = measure_quality(clients_[0]->stats().kept, cfg_.ssim_level, cfg_.ssim_every);
    } catch (const failure& e) {
      result_.failures.push_back("--ssim: " + e.message);
    }
  }

  // --scenario edit: the editor's rates and the viewers' samples.
  void sum_edits() {
    std::vector<double> fresh, first;
    const auto& editor = clients_[0]->stats();
    result_.editor_fps = double(editor.frames.frames) / result_.seconds;
    result_.model = edits_.model_id;
    result_.edits_sent_per_s = double(editor.edits_sent) / result_.seconds;
    result_.edits_applied_per_s = double(editor.applied) / result_.seconds;
    for (std::size_t i = 1; i < clients_.size(); ++i) {
      const auto& s = clients_[i]->stats();
      result_.viewer_fps.push_back(double(s.frames.frames) / result_.seconds);
      append(fresh, s.fresh_ms);
      append(first, s.first_ms);
      if (editor.edits_sent > s.fresh_ms.size()) result_.missed += editor.edits_sent - s.fresh_ms.size();
    }
    result_.latency = spread_of(std::move(fresh));
    result_.first = spread_of(std::move(first));
    std::tie(result_.fps_mean, result_.fps_min) = mean_and_min(result_.viewer_fps);
  }

  run_config cfg_;
  const pid_t server_pid_;
  net::io_context ioc_;
  net::steady_timer timer_;
  client_group group_;
  run_phase phase_;
  edit_log edits_;
  std::vector<std::unique_ptr<latency_client>> clients_;
  cpu_meter cpu_;
  run_result result_;
};

}  // namespace

run_result run_once(const run_plan& plan, const run_config& base, double warmup_s, double seconds_s,
                    pid_t server_pid) {
  return run(plan, base, server_pid).go(warmup_s, seconds_s);
}

}  // namespace roomcast::bench::latency
