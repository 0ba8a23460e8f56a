// SPDX-License-Identifier: Apache-2.0
#include "line_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/io/file.h"

namespace apprentice::cli {

LineSource LineSource::Stdin() { return LineSource(STDIN_FILENO, "<stdin>"); }

LineSource LineSource::Tcp(int port) {
  const int server = ::socket(AF_INET, SOCK_STREAM, 0);
  if (server < 0) throw IoError(fmt::format("socket: {}", std::strerror(errno)));
  const int yes = 1;
  ::setsockopt(server, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // localhost only
  if (::bind(server, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(server, 1) != 0) {
    const std::string why = std::strerror(errno);
    ::close(server);
    throw IoError(fmt::format("--port {}: cannot listen on 127.0.0.1:{}: {}", port, port, why));
  }
  std::fprintf(stderr, "listening on 127.0.0.1:%d\n", port);
  const int client = ::accept(server, nullptr, nullptr);
  ::close(server);
  if (client < 0) throw IoError(fmt::format("accept: {}", std::strerror(errno)));
  return LineSource(client, fmt::format("tcp:{}", port));
}

LineSource::LineSource(LineSource&& o) noexcept
    : fd_(o.fd_), name_(std::move(o.name_)), lines_(std::move(o.lines_)) {
  o.fd_ = -1;
}

LineSource::~LineSource() {
  if (fd_ >= 0 && fd_ != STDIN_FILENO) ::close(fd_);
}

LineSource::LineSource(int fd, std::string name)
    : fd_(fd),
      name_(std::move(name)),
      lines_(std::make_unique<pbd::LiveLineReader>(
          [fd, source = name_](char* data, size_t size) {
            for (;;) {
              const ssize_t n = ::read(fd, data, size);
              if (n < 0 && errno == EINTR) continue;
              if (n < 0) throw IoError(fmt::format("{}: {}", source, std::strerror(errno)));
              return static_cast<size_t>(n);
            }
          },
          name_, io::DefaultReadLimits().max_line_bytes)) {}

}  // namespace apprentice::cli
