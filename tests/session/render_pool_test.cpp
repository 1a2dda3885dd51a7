#include "server/session/render_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <thread>

#include "renderer/image_io.hpp"
#include "server/stream/frame_header.hpp"

namespace roomcast::server {
namespace {

frame_job small_job(std::uint32_t seq, frame_format format = frame_format::jpeg) {
  frame_job job;
  job.scene = std::make_shared<const render::scene>();
  job.view.width = 32;
  job.view.height = 16;
  job.view.format = format;
  job.seq = seq;
  return job;
}

TEST(RenderPool, RendersAndEncodesAFrame) {
  metrics m;
  render_pool pool(1, 1, m);
  for (frame_format format : {frame_format::jpeg, frame_format::png}) {
    std::promise<frame_result> done;
    pool.submit(small_job(5, format), [&](frame_result r) { done.set_value(std::move(r)); });
    const frame_result r = done.get_future().get();
    ASSERT_TRUE(r.message) << r.error;
    const auto h = read_frame_header(*r.message);
    ASSERT_TRUE(h);
    EXPECT_EQ(h->frame, 0u);  // numbered when sent
    EXPECT_EQ(h->seq, 5u);
    EXPECT_EQ(h->width, 32);
    EXPECT_EQ(h->height, 16);
    EXPECT_EQ(h->format, format);
    const std::span<const std::uint8_t> image(r.message->data() + frame_header_size,
                                              r.message->size() - frame_header_size);
    auto decoded = format == frame_format::jpeg ? render::decode_jpeg(image) : render::decode_png(image);
    ASSERT_TRUE(decoded.ok()) << decoded.message();
    EXPECT_EQ(decoded->width, 32);
  }
  EXPECT_NE(m.exposition().find("roomcast_render_seconds_count 2\n"), std::string::npos);
}

TEST(RenderPool, JobsRunInTheOrderTheyCame) {
  metrics m;
  render_pool pool(1, 1, m);
  std::mutex mutex;
  std::vector<std::uint32_t> order;
  std::promise<void> all;
  for (std::uint32_t i = 1; i <= 6; ++i)
    pool.submit(small_job(i), [&, i](frame_result) {
      std::lock_guard lock(mutex);
      order.push_back(i);
      if (order.size() == 6) all.set_value();
    });
  all.get_future().get();
  EXPECT_EQ(order, (std::vector<std::uint32_t>{1, 2, 3, 4, 5, 6}));
}

// Whether the pool has let go of a callback: each captures a token, so the
// token's count falls back to one when the pool destroys the callback.
bool released(const std::shared_ptr<int>& token) {
  return token.use_count() == 1;
}

TEST(RenderPool, StopDropsQueuedJobsAndRefusesNewOnes) {
  metrics m;
  render_pool pool(1, 1, m);
  // The one worker is held inside the first job's callback, so the next two
  // jobs wait in the queue when stop() comes.
  std::promise<void> started, release;
  std::shared_future<void> released_first = release.get_future().share();
  pool.submit(small_job(1), [&](frame_result) {
    started.set_value();
    released_first.wait();
  });
  started.get_future().wait();
  std::atomic<int> ran_queued{0};
  std::vector<std::shared_ptr<int>> tokens;
  const auto submit_counted = [&](std::uint32_t seq) {
    auto token = std::make_shared<int>();
    pool.submit(small_job(seq), [&, token](frame_result) { ++ran_queued; });
    const bool refused = released(token);  // the pool did not keep it
    tokens.push_back(std::move(token));
    return refused;
  };
  EXPECT_FALSE(submit_counted(2));
  EXPECT_FALSE(submit_counted(3));

  // stop() runs while the worker is held. Once a new job is refused, stop has
  // marked the pool stopping and dropped the queue, and the worker may go on.
  std::thread stopper([&] { pool.stop(); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  bool refused = false;
  for (std::uint32_t seq = 4; !refused && std::chrono::steady_clock::now() < deadline; ++seq) {
    refused = submit_counted(seq);
    if (!refused) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(refused) << "a job submitted during stop() was kept";
  release.set_value();
  stopper.join();

  // No queued job ran, and the pool holds none of their callbacks.
  EXPECT_EQ(ran_queued.load(), 0);
  for (const auto& token : tokens) EXPECT_EQ(token.use_count(), 1);
  EXPECT_TRUE(submit_counted(100));
  pool.stop();
  EXPECT_EQ(ran_queued.load(), 0);
}

}  // namespace
}  // namespace roomcast::server
