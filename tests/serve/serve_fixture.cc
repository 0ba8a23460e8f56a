// SPDX-License-Identifier: Apache-2.0
#include "serve/serve_fixture.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apprentice/core/provenance.h"
#include "apprentice/demonstrator/config.h"
#include "apprentice/demonstrator/generate_system.h"
#include "apprentice/io/dataset_io.h"
#include "apprentice/pbd/catalogue.h"
#include "apprentice/pbd/information_system.h"
#include "apprentice/pbd/system.h"
#include "apprentice/serve/client.h"
#include "test_util.h"

namespace apprentice::serve::testing {

const Fixture& Data() {
  static apprentice::testing::TempDir dir;
  static const Fixture fixture = [] {
    Fixture f;
    f.root = dir / "is";
    demonstrator::GenerateOptions g;
    g.subjects = 2;
    g.demos_per_operation = 4;
    g.processes_per_object = 10;
    g.seed = 3;
    g.objects = {"bottle_big"};
    demonstrator::GenerateInformationSystem(f.root, demonstrator::DefaultConfig(),
                                            pbd::DefaultCatalogue(), g);
    const pbd::InformationSystem system = pbd::OpenInformationSystem(f.root);
    pbd::SystemOptions options;
    options.optimise.sweeps = 1;
    pbd::TrainInformationSystem(system, options, CurrentProvenance("serve_test", 3, 1));
    f.models = std::make_shared<const ModelRegistry>(f.root);
    const Dataset data = io::LoadDataset(f.root);
    for (const Demonstration& d : data.demonstrations()) {
      if (!d.FindMetadata("process")) continue;
      Recording r{d.id, {}};
      for (int64_t k = 0; k < d.primary_stream().num_frames(); ++k) {
        r.frames.push_back(primitives::RawFrameOf(d, k));
      }
      f.processes.push_back(std::move(r));
    }
    return f;
  }();
  return fixture;
}

std::string FirstMessage(int port, const std::string& path) {
  WsClient client("127.0.0.1", port, path);
  return client.Receive().value_or("");
}

std::string RefusedField(int port, const std::string& path, const std::string& frame) {
  WsClient client("127.0.0.1", port, path);
  const auto welcome = client.Receive();
  if (!welcome || TypeOf(*welcome) != "welcome") return "";
  client.Send(frame);
  const auto error = client.Receive();
  if (!error || TypeOf(*error) != "error") return "";
  return nlohmann::json::parse(*error)["field"].get<std::string>();
}

std::string TypeOf(const std::string& message) {
  const auto j = nlohmann::json::parse(message, nullptr, false);
  return j.is_object() && j.contains("type") && j["type"].is_string() ? j["type"].get<std::string>()
                                                                      : "";
}

std::vector<std::string> Decisions(const std::vector<std::string>& messages) {
  std::vector<std::string> out;
  for (const std::string& m : messages) {
    const std::string type = TypeOf(m);
    if (type == "operation" || (type == "plan" && m.find("\"final\":true") != std::string::npos)) {
      out.push_back(m);
    }
  }
  return out;
}

std::vector<std::string> Reference(const Recording& r) {
  Session session("ref", Data().models->Find("bottle_big"));
  std::vector<std::string> out;
  int64_t line = 0;
  for (const auto& f : r.frames) session.Push(f, ++line, out);
  session.Finish(std::nullopt, out);
  return Decisions(out);
}

ServerOptions TestOptions(const std::string& plans) {
  ServerOptions o;
  o.port = 0;
  o.tcp_port = 0;
  o.plans = plans;
  o.queue = 4096;
  o.idle_timeout_s = 1.5;
  o.read_timeout_s = 1.5;
  o.max_line_bytes = 4096;
  o.max_message_bytes = 4096;
  o.threads = 2;
  return o;
}

std::string CsvLine(const primitives::RawFrame& f) {
  std::string s = fmt::format("{}", f.time);
  auto add = [&s](double v) { s += std::isfinite(v) ? fmt::format(",{}", v) : std::string(","); };
  for (double v : f.bend) add(v);
  for (double v : f.pressure) add(v);
  for (double v : f.position) add(v);
  for (double v : f.quaternion) add(v);
  return s + "\n";
}

RawSocket::RawSocket(int port, int receive_buffer) {
  fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  if (receive_buffer > 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ADD_FAILURE() << "connect to port " << port << ": " << std::strerror(errno);
  }
}

RawSocket::~RawSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool RawSocket::Send(std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::send(fd_, data.data(), data.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

void RawSocket::ShutdownSend() { ::shutdown(fd_, SHUT_WR); }

std::string RawSocket::ReadAll(std::chrono::milliseconds timeout) {
  std::string out;
  const auto until = std::chrono::steady_clock::now() + timeout;
  char buffer[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    out.append(buffer, static_cast<size_t>(n));
  }
  return out;
}

bool RawSocket::ClosedWithin(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  char buffer[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    if (::recv(fd_, buffer, sizeof buffer, 0) <= 0) return true;
  }
}

std::string HttpGet(int port, const std::string& target) {
  RawSocket s(port);
  s.Send(fmt::format("GET {} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", target));
  return s.ReadAll();
}

std::vector<std::string> StreamWs(int port, const Recording& r) {
  WsClient c("127.0.0.1", port, "/ws?object=bottle_big");
  std::vector<std::string> received;
  for (const auto& f : r.frames) c.Send(FormatFrame(f));
  c.Send(FormatEnd());
  while (auto m = c.Receive()) received.push_back(*m);
  return received;
}

std::vector<std::string> StreamTcp(int port, const Recording& r) {
  RawSocket s(port);
  std::string text = "# object=bottle_big\n";
  for (const auto& f : r.frames) text += CsvLine(f);
  // Reads while it sends, as a client must (the server drops one that does not).
  std::string received;
  std::thread reader([&s, &received] { received = s.ReadAll(); });
  s.Send(text);
  s.ShutdownSend();
  reader.join();
  return Lines(received);
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t nl = std::min(text.find('\n', begin), text.size());
    out.push_back(text.substr(begin, nl - begin));
    begin = nl + 1;
  }
  return out;
}

}  // namespace apprentice::serve::testing
