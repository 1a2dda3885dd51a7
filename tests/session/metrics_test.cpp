#include "server/session/metrics.hpp"

#include <gtest/gtest.h>

namespace roomcast::server {
namespace {

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Metrics, HistogramBucketsAreCumulative) {
  metrics m;
  m.render_seconds.observe(0.0005);
  m.render_seconds.observe(0.02);
  m.render_seconds.observe(3);
  const std::string text = m.exposition();
  EXPECT_TRUE(contains(text, "# TYPE roomcast_render_seconds histogram\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_bucket{le=\"0.001\"} 1\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_bucket{le=\"0.01\"} 1\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_bucket{le=\"0.025\"} 2\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_bucket{le=\"1\"} 2\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_bucket{le=\"+Inf\"} 3\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_sum 3.0205\n"));
  EXPECT_TRUE(contains(text, "roomcast_render_seconds_count 3\n"));
}

TEST(Metrics, CountersAndGauges) {
  metrics m;
  m.frames_sent += 3;
  m.clients += 2;
  const std::string text = m.exposition();
  EXPECT_TRUE(contains(text, "# TYPE roomcast_frames_sent_total counter\nroomcast_frames_sent_total 3\n"));
  EXPECT_TRUE(contains(text, "# TYPE roomcast_clients gauge\nroomcast_clients 2\n"));
  EXPECT_TRUE(text.ends_with("\n"));
}

TEST(Metrics, TheNodeIdIsAnInfoMetricWhenSet) {
  metrics m;
  EXPECT_FALSE(contains(m.exposition(), "roomcast_node_info"));
  m.node = "rc2";
  EXPECT_TRUE(
      contains(m.exposition(), "# TYPE roomcast_node_info gauge\nroomcast_node_info{node=\"rc2\"} 1\n"));
}

}  // namespace
}  // namespace roomcast::server
