// SPDX-License-Identifier: Apache-2.0
// Hostile clients (issue 19): each is refused on its own connection while 8
// honest streams go on, and the honest streams' decisions equal an offline
// run without any attacker.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include <nlohmann/json.hpp>

#include "apprentice/serve/client.h"
#include "apprentice/serve/server.h"
#include "serve/serve_fixture.h"

namespace apprentice::serve {
namespace {

using testing::Data;
using ::testing::HasSubstr;
using testing::RawSocket;
using Ms = std::chrono::milliseconds;

int64_t RssKib() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      int64_t kib = 0;
      status >> kib;
      return kib;
    }
  }
  return 0;
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define APPRENTICE_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(APPRENTICE_TEST_ASAN)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// 100 MB without a line end: refused at the line limit, quickly, with
// bounded memory.
void LongLine(int port) {
  RawSocket s(port);
  ASSERT_TRUE(s.Send("# object=bottle_big\n"));
  const auto start = std::chrono::steady_clock::now();
  const int64_t rss = RssKib();
  const std::string chunk(1 << 20, '1');
  int64_t sent = 0;
  while (sent < 100 * (1 << 20) && s.Send(chunk)) sent += static_cast<int64_t>(chunk.size());
  const std::string answer = s.ReadAll(Ms(5000));
  EXPECT_THAT(answer, HasSubstr("a line longer than 4096 bytes"));
  EXPECT_THAT(answer, HasSubstr(R"("reason":"error")"));
  EXPECT_LT(SecondsSince(start), 10.0);
  // Under AddressSanitizer freed blocks stay resident in its quarantine (256 MB
  // by default), so the process's RSS says nothing about the reader's bound
  // there; the release build of this test asserts it.
  if (!kAddressSanitizer) {
    EXPECT_LT(RssKib() - rss, 64 * 1024) << "kiB grown while reading 100 MB";
  }
}

void NulFlood(int port) {
  RawSocket s(port);
  s.Send("# object=bottle_big\n");
  const std::string nul(1 << 16, '\0');
  for (int i = 0; i < 64 && s.Send(nul); ++i) {
  }
  const std::string answer = s.ReadAll(Ms(5000));
  EXPECT_THAT(answer, HasSubstr("a NUL byte"));
}

// A client that starts a line and goes silent: closed by the idle timeout.
void HalfOpen(int port) {
  RawSocket s(port);
  s.Send("# object=bottle_big\n0.0,10,10");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(s.ClosedWithin(Ms(8000)));
  EXPECT_GE(SecondsSince(start), 1.0);
}

void Probes(int http_port, int tcp_port) {
  for (int i = 0; i < 1000; ++i) RawSocket s(i % 2 ? http_port : tcp_port);
}

// A client that sends and never reads: told, then dropped alone.
void SlowConsumer(int port) {
  RawSocket s(port, 4096);
  const primitives::RawFrame& f = Data().processes.at(9).frames.at(0);
  std::string text = "# object=bottle_big\n" + testing::CsvLine(f);
  // Every repeat is out of time order: one error message each, more than the
  // socket buffers hold (up to 4 MiB, net.ipv4.tcp_wmem).
  for (int i = 0; i < 60000; ++i) text += testing::CsvLine(f);
  s.Send(text);
  EXPECT_TRUE(s.ClosedWithin(Ms(20000)));
}

void MalformedJson(int port) {
  WsClient c("127.0.0.1", port, "/ws?object=bottle_big");
  for (int i = 0; i < 200; ++i) c.Send(i % 2 ? "{\"type\":" : std::string(100, '\0'));
  c.Send(FormatEnd());
  int errors = 0;
  while (auto m = c.Receive()) errors += testing::TypeOf(*m) == "error";
  EXPECT_EQ(errors, 200);
}

TEST(Hostile, EachAttackerIsRefusedAloneWhileEightStreamsGoOn) {
  ServerOptions options = testing::TestOptions();
  options.queue = 64;
  options.threads = 2;
  Server server(Data().models, options);
  server.Start();
  const int http = server.port();
  const int tcp = server.tcp_port();
  const auto& processes = Data().processes;
  ASSERT_GE(processes.size(), 10u);

  std::vector<std::future<std::vector<std::string>>> honest;
  for (size_t i = 0; i < 8; ++i) {
    const testing::Recording& r = processes[i];
    honest.push_back(std::async(std::launch::async, [http, tcp, i, &r] {
      return i % 2 ? testing::StreamTcp(tcp, r) : testing::StreamWs(http, r);
    }));
  }
  std::vector<std::thread> attackers;
  attackers.emplace_back(LongLine, tcp);
  attackers.emplace_back(NulFlood, tcp);
  attackers.emplace_back(HalfOpen, tcp);
  attackers.emplace_back(Probes, http, tcp);
  attackers.emplace_back(SlowConsumer, tcp);
  attackers.emplace_back(MalformedJson, http);
  for (auto& a : attackers) a.join();
  for (size_t i = 0; i < 8; ++i) {
    const std::vector<std::string> received = honest[i].get();
    EXPECT_EQ(testing::Decisions(received), testing::Reference(processes[i])) << "stream " << i;
    ASSERT_FALSE(received.empty());
    EXPECT_THAT(received.back(), HasSubstr(R"("reason":"client")"))
        << "stream " << i << ": " << received.size() << " messages";
  }
  const std::string metrics = testing::HttpGet(http, "/metrics");
  EXPECT_THAT(metrics, HasSubstr("apprentice_slow_clients_dropped_total 1\n"));
  EXPECT_EQ(server.metrics().sessions(), 0);
  // The server still serves.
  EXPECT_THAT(testing::HttpGet(http, "/health"), HasSubstr("200 OK"));
  server.Stop();
}

}  // namespace
}  // namespace apprentice::serve
