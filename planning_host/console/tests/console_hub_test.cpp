// ConsoleHub: bounded drop-oldest client queues that never block the publisher, the
// inbox and its answers, and the console's address/token rules.
#include <gtest/gtest.h>

#include <thread>

#include "planning_host/console/console_hub.hpp"
#include "planning_host/console/console_server.hpp"

namespace rig::planning {
namespace {

using std::chrono::milliseconds;

TEST(ConsoleHub, NewClientGetsWelcomeThenLatestSnapshot) {
  ConsoleHub hub;
  hub.set_welcome("map");
  hub.publish_snapshot("s1");
  hub.publish_snapshot("s2");
  auto q = hub.connect();
  EXPECT_EQ(q->pop(milliseconds(0)), "map");
  EXPECT_EQ(q->pop(milliseconds(0)), "s2");
  EXPECT_EQ(q->pop(milliseconds(0)), std::nullopt);
  hub.publish("e");
  EXPECT_EQ(q->pop(milliseconds(0)), "e");
}

TEST(ConsoleHub, SlowClientDropsOldestAndIsCounted) {
  ConsoleHub hub(4);
  auto slow = hub.connect();
  auto fast = hub.connect();
  for (int i = 0; i < 10; ++i) {
    hub.publish("m" + std::to_string(i));
    EXPECT_EQ(fast->pop(milliseconds(0)), "m" + std::to_string(i));
  }
  EXPECT_EQ(slow->size(), 4u);
  EXPECT_EQ(slow->dropped(), 6u);
  EXPECT_EQ(fast->dropped(), 0u);
  EXPECT_EQ(slow->pop(milliseconds(0)), "m6");  // the newest four are kept
  EXPECT_EQ(hub.stats().dropped, 6u);
  hub.disconnect(slow);
  EXPECT_EQ(hub.stats().clients, 1u);
  EXPECT_EQ(hub.stats().dropped, 6u);  // still counted after it left
}

TEST(ConsoleHub, InboxIsBoundedAndAnswered) {
  ConsoleHub hub(8, 2);
  auto a = hub.submit(OperatorCommand{.verb = OperatorVerb::Pause}, "t");
  auto b = hub.submit(OperatorCommand{.verb = OperatorVerb::Resume}, "t");
  EXPECT_TRUE(a && b);
  EXPECT_EQ(hub.submit(OperatorCommand{}, "t"), nullptr);
  EXPECT_EQ(hub.stats().inbox_refused, 1u);
  std::thread planner([&] {
    for (const auto& p : hub.drain()) ConsoleHub::answer(*p, p->command.verb == OperatorVerb::Pause, "done");
  });
  EXPECT_TRUE(ConsoleHub::wait_answer(*a, milliseconds(5000)));
  EXPECT_TRUE(ConsoleHub::wait_answer(*b, milliseconds(5000)));
  planner.join();
  EXPECT_TRUE(a->accepted);
  EXPECT_FALSE(b->accepted);
  EXPECT_TRUE(hub.drain().empty());
}

TEST(ConsoleHub, ShutDownClosesClientsAndRefusesPending) {
  ConsoleHub hub;
  auto q = hub.connect();
  auto p = hub.submit(OperatorCommand{}, "t");
  hub.shut_down();
  EXPECT_TRUE(q->closed());
  EXPECT_EQ(q->pop(milliseconds(0)), std::nullopt);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->answered);
  EXPECT_FALSE(p->accepted);
  EXPECT_TRUE(hub.connect()->closed());
}

TEST(ConsoleAddress, ParsesAndRefusesNamed) {
  auto a = parse_console_address("127.0.0.1:9000");
  ASSERT_TRUE(std::holds_alternative<ConsoleAddress>(a));
  EXPECT_EQ(std::get<ConsoleAddress>(a).port, 9000);
  EXPECT_TRUE(std::get<ConsoleAddress>(a).loopback());
  auto d = parse_console_address(":8000");
  EXPECT_EQ(std::get<ConsoleAddress>(d).host, "127.0.0.1");
  auto any = parse_console_address("0.0.0.0");
  EXPECT_EQ(std::get<ConsoleAddress>(any).port, kDefaultConsolePort);
  EXPECT_FALSE(std::get<ConsoleAddress>(any).loopback());
  EXPECT_NE(std::get<std::string>(parse_console_address("127.0.0.1:70000")).find("port must be 1..65535"), std::string::npos);
  EXPECT_NE(std::get<std::string>(parse_console_address("example.com:80")).find("host must be"), std::string::npos);
  EXPECT_NE(std::get<std::string>(parse_console_address("1.2.3:80")).find("host must be"), std::string::npos);
}

// Every address needs a token, the loopback too (issue 26: any web page can reach it).
TEST(ConsoleAddress, EveryAddressNeedsAToken) {
  ConsoleOptions o;
  ASSERT_TRUE(console_options_refusal(o));
  EXPECT_NE(console_options_refusal(o)->find("needs a token"), std::string::npos);
  o.address.host = "192.168.1.5";
  ASSERT_TRUE(console_options_refusal(o));
  o.token = "0123456789abcdef";
  EXPECT_FALSE(console_options_refusal(o));
  // Every address: no Host a client sends is 0.0.0.0, so the Host check would refuse all
  // but the loopback's. The address the clients use is what to give.
  o.address.host = "0.0.0.0";
  ASSERT_TRUE(console_options_refusal(o));
  EXPECT_NE(console_options_refusal(o)->find("the address clients use"), std::string::npos);
  EXPECT_TRUE(token_matches("0123456789abcdef", o.token));
  EXPECT_FALSE(token_matches("0123456789abcdeX", o.token));
  EXPECT_FALSE(token_matches("0123456789abcde", o.token));
  EXPECT_FALSE(token_matches("", o.token));
}

}  // namespace
}  // namespace rig::planning
