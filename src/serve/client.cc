// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/client.h"

// Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>.
#include <utility>

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "apprentice/core/error.h"

namespace apprentice::serve {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {
// Messages Send may queue before it waits for the writes.
constexpr size_t kMaxOutbox = 1024;
}  // namespace

struct WsClient::Impl {
  asio::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  std::string where;
  std::thread thread;

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::string> inbox, outbox;  // outbox: written by the thread
  bool writing = false;
  bool closed = false;

  void Read() {
    ws.async_read(buffer, [this](beast::error_code ec, size_t) {
      std::lock_guard lock(mutex);
      if (ec) {
        closed = true;
        changed.notify_all();
        return;
      }
      inbox.push_back(beast::buffers_to_string(buffer.data()));
      buffer.consume(buffer.size());
      changed.notify_all();
      Read();
    });
  }
  // On the thread, with `mutex` held.
  void WriteFront() {
    writing = true;
    ws.async_write(asio::buffer(outbox.front()), [this](beast::error_code ec, size_t) {
      std::lock_guard lock(mutex);
      outbox.pop_front();
      writing = false;
      if (ec) {
        closed = true;
        outbox.clear();
      } else if (!outbox.empty()) {
        WriteFront();
      }
      changed.notify_all();
    });
  }
};

WsClient::WsClient(const std::string& host, int port, const std::string& target)
    : impl_(std::make_unique<Impl>()) {
  impl_->where = fmt::format("ws://{}:{}{}", host, port, target);
  try {
    tcp::resolver resolver(impl_->ioc);
    beast::get_lowest_layer(impl_->ws).connect(resolver.resolve(host, std::to_string(port)));
    impl_->ws.handshake(fmt::format("{}:{}", host, port), target);
    impl_->ws.text(true);
  } catch (const boost::system::system_error& e) {
    throw IoError(fmt::format("{}: {}", impl_->where, e.code().message()));
  }
  impl_->Read();
  impl_->thread = std::thread([this] { impl_->ioc.run(); });
}

WsClient::~WsClient() {
  asio::post(impl_->ioc, [this] { beast::get_lowest_layer(impl_->ws).close(); });
  impl_->thread.join();
}

void WsClient::Send(const std::string& text) {
  std::unique_lock lock(impl_->mutex);
  impl_->changed.wait(lock, [this] { return impl_->closed || impl_->outbox.size() < kMaxOutbox; });
  if (impl_->closed)
    throw IoError(fmt::format("{}: cannot send: the connection is closed", impl_->where));
  impl_->outbox.push_back(text);
  if (impl_->outbox.size() == 1 && !impl_->writing) {
    asio::post(impl_->ioc, [this] {
      std::lock_guard l(impl_->mutex);
      if (!impl_->writing && !impl_->outbox.empty() && !impl_->closed) impl_->WriteFront();
    });
  }
}

std::optional<std::string> WsClient::Receive(std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  impl_->changed.wait_for(lock, timeout, [this] { return impl_->closed || !impl_->inbox.empty(); });
  if (impl_->inbox.empty()) return std::nullopt;
  std::string m = std::move(impl_->inbox.front());
  impl_->inbox.pop_front();
  return m;
}

void WsClient::Close() {
  {
    std::unique_lock lock(impl_->mutex);
    impl_->changed.wait_for(lock, std::chrono::seconds(2),
                            [this] { return impl_->closed || impl_->outbox.empty(); });
    if (impl_->closed) return;
  }
  asio::post(impl_->ioc, [this] {
    impl_->ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
  });
  std::unique_lock lock(impl_->mutex);
  impl_->changed.wait_for(lock, std::chrono::seconds(2), [this] { return impl_->closed; });
}

bool WsClient::closed() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->closed;
}

}  // namespace apprentice::serve
