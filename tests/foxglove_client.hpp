#pragma once
// A Foxglove WebSocket client (foxglove.websocket.v1) for the view's test and
// benchmark: blocking reads on Boost.Beast, frames sorted into text (JSON)
// and message data by subscription id.

#include <sys/socket.h>

#include <utility>  // before asio: boost 1.74 uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <nlohmann/json.hpp>

#include "file_contents.hpp"

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <regex>
#include <thread>
#include <string>
#include <vector>

namespace comap::testing {

namespace foxglove_client_detail {
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

/// A Message Data frame's subscription id and payload; nullopt for any other frame.
inline std::optional<std::pair<std::uint32_t, std::string>> message_of(const std::string& frame) {
  if (frame.size() < 13 || static_cast<unsigned char>(frame[0]) != 0x01) return std::nullopt;
  std::uint32_t sub = 0;
  for (int i = 3; i >= 0; --i) sub = (sub << 8) | static_cast<unsigned char>(frame[1 + static_cast<std::size_t>(i)]);
  return std::make_pair(sub, frame.substr(13));
}

/// The port `comap view --port 0` printed in its log, waiting up to
/// `within` while `alive()` holds; 0 if it printed none.
template <class Alive>
std::uint16_t view_port_from_log(const std::string& log_path, Alive alive, std::chrono::seconds within = 30s) {
  const std::regex address(R"(http://127\.0\.0\.1:([0-9]+)/)");
  for (const auto until = Clock::now() + within; Clock::now() < until && alive();) {
    std::smatch m;
    const std::string log = read_text(log_path);
    if (std::regex_search(log, m, address)) return static_cast<std::uint16_t>(std::stoi(m[1]));
    std::this_thread::sleep_for(100ms);
  }
  return 0;
}

/// A client on 127.0.0.1:`port` with blocking reads that give up after 20 s.
class FoxgloveClient {
 public:
  explicit FoxgloveClient(std::uint16_t port) : ws_(io_) {
    tcp::resolver resolver(io_);
    asio::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    // Channels stream at 5 Hz: a read that waits this long means the view is
    // stuck (Beast's stream is unusable after a timed-out read anyway).
    timeval timeout{20, 0};
    setsockopt(ws_.next_layer().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::request_type& req) { req.set(http::field::sec_websocket_protocol, "foxglove.websocket.v1"); }));
    websocket::response_type res;
    ws_.handshake(res, "127.0.0.1", "/");
    subprotocol_ = std::string(res[http::field::sec_websocket_protocol]);
    ws_.read_message_max(64 << 20);
  }

  struct Frame {
    bool text{false};
    std::string data;
  };
  /// The next frame, or nullopt when the connection ended (closed by the
  /// server, or nothing came for 20 s).
  std::optional<Frame> read() {
    if (closed_) return std::nullopt;
    beast::flat_buffer buffer;
    beast::error_code ec;
    ws_.read(buffer, ec);
    if (ec) {
      closed_ = true;
      last_error_ = ec.message();
      if (ec == websocket::error::closed) close_code_ = ws_.reason().code;
      return std::nullopt;
    }
    return Frame{ws_.got_text(), beast::buffers_to_string(buffer.data())};
  }
  /// The next JSON text message (binary frames are kept for read_message).
  std::optional<json> read_text(std::chrono::seconds within = 10s) {
    const auto deadline = Clock::now() + within;
    while (Clock::now() < deadline) {
      auto f = read();
      if (!f) return std::nullopt;
      if (f->text) return json::parse(f->data);
      binary_.push_back(std::move(f->data));
    }
    return std::nullopt;
  }
  /// False when the connection broke while writing (the server may close
  /// it in the middle of a frame over its limit).
  bool send_text(const std::string& text) {
    ws_.text(true);
    beast::error_code ec;
    ws_.write(asio::buffer(text), ec);
    return !ec;
  }
  void send_binary(const std::string& bytes) {
    ws_.binary(true);
    ws_.write(asio::buffer(bytes));
  }
  /// Messages by subscription id, read until `done` holds or time runs out.
  template <class Done>
  bool collect(std::map<std::uint32_t, json>& latest, std::vector<json>& statuses, Done done,
               std::chrono::seconds within = 60s) {
    const auto deadline = Clock::now() + within;
    auto take = [&](const std::string& d) {
      if (auto m = message_of(d)) latest[m->first] = json::parse(m->second);
      else ++malformed_;
    };
    for (auto& d : binary_) take(d);
    binary_.clear();
    while (Clock::now() < deadline) {
      if (done()) return true;
      auto f = read();
      if (!f) return false;
      if (f->text) statuses.push_back(json::parse(f->data));
      else take(f->data);
    }
    return false;
  }
  bool closed() const { return closed_; }
  /// Binary frames that were no Message Data (too short, another opcode).
  int malformed() const { return malformed_; }
  const std::string& last_error() const { return last_error_; }
  /// The close code the server sent, once it closed.
  int close_code() const { return close_code_; }
  const std::string& subprotocol() const { return subprotocol_; }

 private:
  asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
  std::string subprotocol_;
  std::vector<std::string> binary_;
  bool closed_{false};
  std::string last_error_;
  int close_code_{0};
  int malformed_{0};
};

inline std::string client_message(std::uint32_t channel, const json& payload) {
  std::string out(1, '\x01');
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((channel >> (8 * i)) & 0xFF));
  return out + payload.dump();
}

}  // namespace foxglove_client_detail

using foxglove_client_detail::client_message;
using foxglove_client_detail::message_of;
using foxglove_client_detail::view_port_from_log;
using foxglove_client_detail::FoxgloveClient;

}  // namespace comap::testing
