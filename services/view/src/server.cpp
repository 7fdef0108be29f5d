#include "comap/view/server.hpp"

#include <utility>  // before asio: boost 1.74 uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/beast.hpp>

#include <atomic>
#include <chrono>
#include <deque>
#include <list>
#include <map>
#include <thread>

#include "comap/core/result.hpp"

namespace comap::view {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

// Beyond this a frame is not even read: the connection is closed with 1009
// (message too big). Between SessionLimits::max_frame_bytes and this, the
// frame is read and refused with a status message.
constexpr std::size_t kHardFrameLimit = 1 << 20;
constexpr std::size_t kRequestLimit = 8 * 1024;  // an HTTP request's header and body

bool offers_subprotocol(const http::request<http::string_body>& req) {
  const std::string offered(req[http::field::sec_websocket_protocol]);
  std::size_t at = 0;
  while (at <= offered.size()) {
    std::size_t end = offered.find(',', at);
    if (end == std::string::npos) end = offered.size();
    std::string word = offered.substr(at, end - at);
    word.erase(0, word.find_first_not_of(' '));
    word.erase(word.find_last_not_of(' ') + 1);
    if (word == kSubprotocol) return true;
    at = end + 1;
  }
  return false;
}

/// The value of `key` in the request target's query ("/?token=abc"), or "".
std::string query_value(std::string_view target, const std::string& key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return "";
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    if (pair.substr(0, key.size() + 1) == key + "=") return std::string(pair.substr(key.size() + 1));
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return "";
}

}  // namespace

class WsSession;

// Handlers and sessions hold a plain pointer to it: it outlives the io
// thread (joined first), and the members sessions touch when the io_context
// destroys the handlers still pending are declared before it.
struct Server::Impl {
  ServerOptions options;
  std::vector<Channel> channels;
  std::set<std::string> client_topics;
  ClientMessageHandler on_message;
  std::atomic<std::size_t> connected{0};
  std::list<std::weak_ptr<WsSession>> sessions;  // the io thread's only
  // Each channel's last message, for a client that subscribes after it was
  // published (the map of a finished episode changes no more). The io thread's only.
  std::map<std::uint32_t, std::shared_ptr<const std::string>> latest;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::thread thread;

  void accept();
  void deliver(std::uint32_t channel, const std::shared_ptr<const std::string>& payload);
};

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, Server::Impl* server, bool may_publish)
      : ws_(std::move(socket)),
        server_(server),
        protocol_(server_->channels, server_->client_topics, may_publish, server_->options.limits) {
    ++server_->connected;
  }
  ~WsSession() { --server_->connected; }

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([name = server_->options.name](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, name);
    }));
    ws_.read_message_max(kHardFrameLimit);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->reply(self->protocol_.server_info(self->server_->options.name));
      self->reply(self->protocol_.advertise());
      self->read();
    });
  }

  void deliver(std::uint32_t channel, const std::shared_ptr<const std::string>& payload) {
    if (protocol_.subscriptions_of(channel).empty()) return;
    pending_[channel] = payload;  // a message not sent yet is replaced: the newest wins
    write_next();
  }

 private:
  void reply(std::string text) {
    if (replies_.size() >= server_->options.max_replies) {
      if (!dropping_) replies_.push_back(status_text(StatusLevel::kWarning, "too many requests: replies are dropped"));
      dropping_ = true;
      return;
    }
    dropping_ = false;
    replies_.push_back(std::move(text));
    write_next();
  }

  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;  // closed, or a frame over the hard limit (closed with 1009 by beast)
      const std::string frame = beast::buffers_to_string(self->in_.data());
      self->in_.consume(self->in_.size());
      Reaction r = self->ws_.got_text() ? self->protocol_.on_text(frame) : self->protocol_.on_binary(frame);
      for (auto& text : r.replies) self->reply(std::move(text));
      for (const std::uint32_t channel : r.subscribed)
        if (auto it = self->server_->latest.find(channel); it != self->server_->latest.end())
          self->deliver(channel, it->second);
      if (r.message && self->server_->on_message) {
        std::optional<std::string> refused;
        try {
          refused = self->server_->on_message(*r.message);
        } catch (const std::exception& e) {
          refused = std::string("refused: ") + e.what();
        }
        if (refused) self->reply(status_text(StatusLevel::kError, *refused));
      }
      self->read();
    });
  }

  void write_next() {
    if (writing_) return;
    if (!replies_.empty()) {
      out_ = std::move(replies_.front());
      replies_.pop_front();
      ws_.text(true);
    } else if (!frames_.empty()) {
      out_ = std::move(frames_.front());
      frames_.pop_front();
      ws_.binary(true);
    } else if (!pending_.empty()) {
      // Round robin over the channels, so a busy one cannot starve the others.
      auto it = pending_.upper_bound(last_channel_);
      if (it == pending_.end()) it = pending_.begin();
      last_channel_ = it->first;
      const std::uint64_t t = wall_clock_ns();
      for (const std::uint32_t sub : protocol_.subscriptions_of(it->first)) frames_.push_back(message_data(sub, t, *it->second));
      pending_.erase(it);
      return write_next();  // its frames (none if it was unsubscribed meanwhile)
    } else {
      return;
    }
    writing_ = true;
    ws_.async_write(asio::buffer(out_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) return;
      self->write_next();
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  Server::Impl* server_;
  Session protocol_;
  beast::flat_buffer in_;
  std::deque<std::string> replies_;
  bool dropping_{false};
  std::deque<std::string> frames_;  // message frames of one channel's latest message, one per subscription
  std::map<std::uint32_t, std::shared_ptr<const std::string>> pending_;  // channel -> latest payload not sent
  std::uint32_t last_channel_{0};
  std::string out_;
  bool writing_{false};
};

namespace {

/// One HTTP exchange: the page, a 404, or the upgrade to a Foxglove session.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Server::Impl* server)
      : stream_(std::move(socket)), server_(server) {}

  void start() {
    parser_.emplace();
    parser_->header_limit(kRequestLimit);
    parser_->body_limit(kRequestLimit);
    stream_.expires_after(std::chrono::seconds(10));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      self->handle(self->parser_->release());
    });
  }

 private:
  void handle(http::request<http::string_body> req) {
    const std::string_view target(req.target().data(), req.target().size());
    if (websocket::is_upgrade(req)) {
      if (!offers_subprotocol(req)) return respond(req, http::status::bad_request, "text/plain",
                                                   std::string("this WebSocket speaks ") + kSubprotocol + " only\n");
      if (server_->connected >= server_->options.max_clients)
        return respond(req, http::status::service_unavailable, "text/plain", "too many clients\n");
      const bool may_publish = server_->options.token.empty() || query_value(target, "token") == server_->options.token;
      stream_.expires_never();
      auto session = std::make_shared<WsSession>(stream_.release_socket(), server_, may_publish);
      server_->sessions.push_back(session);
      session->start(std::move(req));
      return;
    }
    const std::string_view path = target.substr(0, target.find('?'));
    if (req.method() != http::verb::get) return respond(req, http::status::method_not_allowed, "text/plain", "GET only\n");
    if (path == "/" || path == "/index.html") return respond(req, http::status::ok, "text/html; charset=utf-8", server_->options.page);
    respond(req, http::status::not_found, "text/plain", "not found\n");
  }

  void respond(const http::request<http::string_body>& req, http::status status, const char* type, std::string body) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req.version());
    res->set(http::field::server, server_->options.name);
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(false);
    res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code, std::size_t) {
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    });
  }

  beast::tcp_stream stream_;
  Server::Impl* server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) std::make_shared<HttpSession>(std::move(socket), this)->start();
    accept();
  });
}

void Server::Impl::deliver(std::uint32_t channel, const std::shared_ptr<const std::string>& payload) {
  latest[channel] = payload;
  for (auto it = sessions.begin(); it != sessions.end();) {
    if (auto s = it->lock()) {
      s->deliver(channel, payload);
      ++it;
    } else {
      it = sessions.erase(it);
    }
  }
}

Server::Server(ServerOptions options, std::vector<Channel> channels, std::set<std::string> client_topics,
               ClientMessageHandler on_message)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->channels = std::move(channels);
  impl_->client_topics = std::move(client_topics);
  impl_->on_message = std::move(on_message);
  const std::string where = impl_->options.bind + ":" + std::to_string(impl_->options.port);
  beast::error_code ec;
  const auto address = asio::ip::make_address(impl_->options.bind, ec);
  if (ec) throw Exception(ErrorCode::kInvalidArgument, "view: --bind " + impl_->options.bind + " is not an IP address");
  const tcp::endpoint endpoint(address, impl_->options.port);
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec) impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw Exception(ErrorCode::kIoError, "view: cannot listen on " + where + ": " + ec.message());
  impl_->accept();
  impl_->thread = std::thread([impl = impl_.get()] { impl->io.run(); });
}

Server::~Server() {
  asio::post(impl_->io, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    impl->io.stop();
  });
  impl_->thread.join();
}

std::uint16_t Server::port() const { return impl_->acceptor.local_endpoint().port(); }

void Server::publish(std::uint32_t channel, std::string payload) {
  auto shared = std::make_shared<const std::string>(std::move(payload));
  asio::post(impl_->io, [impl = impl_.get(), channel, shared] { impl->deliver(channel, shared); });
}

std::size_t Server::clients() const { return impl_->connected.load(); }

}  // namespace comap::view
