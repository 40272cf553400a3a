// "ipc://@*" (protocol/transport/transport.cpp): a fresh Linux abstract-namespace socket per
// Router, no file created, and a real round trip through it.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "transport/transport.hpp"

using namespace fsi::transport;
using namespace std::chrono_literals;

TEST(Endpoint, OtherEndpointsPassUnchanged) {
  EXPECT_EQ(concrete_endpoint("tcp://127.0.0.1:*"), "tcp://127.0.0.1:*");
  EXPECT_EQ(concrete_endpoint("ipc:///tmp/x"), "ipc:///tmp/x");
  EXPECT_EQ(concrete_endpoint("ipc://@named"), "ipc://@named");
}

TEST(Endpoint, AbstractWildcardGivesDistinctNames) {
  const std::string a = concrete_endpoint("ipc://@*"), b = concrete_endpoint("ipc://@*");
  EXPECT_EQ(a.rfind("ipc://@fsi-coupler-", 0), 0u) << a;
  EXPECT_NE(a, b);
}

TEST(Endpoint, AbstractWildcardRoundTrip) {
  const auto cwd_before = std::distance(std::filesystem::directory_iterator("."), std::filesystem::directory_iterator{});
  zmq::context_t ctx_r(1), ctx_d(1);
  Options o;
  Router r(ctx_r, "ipc://@*", o);
  ASSERT_EQ(r.endpoint().rfind("ipc://@fsi-coupler-", 0), 0u) << r.endpoint();
  Router r2(ctx_r, "ipc://@*", o);
  EXPECT_NE(r.endpoint(), r2.endpoint());
  Dealer d(ctx_d, r.endpoint(), "fluid", o);
  d.send(zmq::message_t(std::string(300, 'x')));
  WaitResult got;
  for (int k = 0; k < 50 && !got.message; ++k) got = r.wait(100ms);
  ASSERT_TRUE(got.message.has_value());
  EXPECT_EQ(got.message->peer, "fluid");
  EXPECT_EQ(got.message->frame.bytes().size(), 300u);
  ASSERT_TRUE(r.send("fluid", zmq::message_t(std::string(5, 'y'))));
  WaitResult back;
  for (int k = 0; k < 50 && !back.message; ++k) back = d.wait(100ms);
  ASSERT_TRUE(back.message.has_value());
  EXPECT_EQ(back.message->frame.bytes().size(), 5u);
  const auto cwd_after = std::distance(std::filesystem::directory_iterator("."), std::filesystem::directory_iterator{});
  EXPECT_EQ(cwd_before, cwd_after) << "an abstract socket must not create a file";
}
