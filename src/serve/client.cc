// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/client.h"

// Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>.
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::serve {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

struct WsClient::Impl {
  asio::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  std::string where;
  bool closed = false;
};

WsClient::WsClient(const std::string& host, int port, const std::string& target)
    : impl_(std::make_unique<Impl>()) {
  impl_->where = fmt::format("ws://{}:{}{}", host, port, target);
  try {
    tcp::resolver resolver(impl_->ioc);
    beast::get_lowest_layer(impl_->ws).expires_after(std::chrono::seconds(10));
    beast::get_lowest_layer(impl_->ws).connect(resolver.resolve(host, std::to_string(port)));
    beast::get_lowest_layer(impl_->ws).expires_never();
    impl_->ws.handshake(fmt::format("{}:{}", host, port), target);
    impl_->ws.text(true);
  } catch (const boost::system::system_error& e) {
    throw IoError(fmt::format("{}: {}", impl_->where, e.code().message()));
  }
}

WsClient::~WsClient() = default;

void WsClient::Send(const std::string& text) {
  beast::error_code ec;
  impl_->ws.write(asio::buffer(text), ec);
  if (ec) throw IoError(fmt::format("{}: cannot send: {}", impl_->where, ec.message()));
}

std::optional<std::string> WsClient::Receive(std::chrono::milliseconds timeout) {
  if (impl_->closed) return std::nullopt;
  std::optional<std::string> result;
  bool done = false;
  impl_->ws.async_read(impl_->buffer, [&](beast::error_code ec, size_t) {
    done = true;
    if (ec) {
      impl_->closed = true;
      return;
    }
    result = beast::buffers_to_string(impl_->buffer.data());
    impl_->buffer.consume(impl_->buffer.size());
  });
  impl_->ioc.restart();
  impl_->ioc.run_for(timeout);
  if (!done) {
    // Nothing within the timeout: the connection cannot be read again
    // reliably after a cancelled read, so it is closed.
    beast::get_lowest_layer(impl_->ws).close();
    impl_->ioc.restart();
    impl_->ioc.run();
    impl_->closed = true;
  }
  return result;
}

void WsClient::Close() {
  if (impl_->closed) return;
  beast::get_lowest_layer(impl_->ws).expires_after(std::chrono::seconds(2));
  beast::error_code ec;
  impl_->ws.close(websocket::close_code::normal, ec);
  impl_->closed = true;
}

bool WsClient::closed() const { return impl_->closed; }

}  // namespace apprentice::serve
