// ZeroMQ transport of the coupling protocol (no knowledge of message meaning).
//
// The coupler binds a ROUTER, each participant connects a DEALER whose routing id is its name.
// Liveness: ZMQ heartbeats (ZMQ_HEARTBEAT_IVL/TIMEOUT) make libzmq drop a dead or frozen peer's
// connection; a socket monitor reports the disconnect, and ROUTER_MANDATORY makes a send to a
// vanished peer fail (EHOSTUNREACH) so the coupler can tell which peer is gone. Heartbeats are
// answered by libzmq's I/O thread, so the application keeps its own per-window deadline too.
#pragma once
#include <flatbuffers/flatbuffers.h>

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "curve.hpp"

namespace fsi::transport {

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  int heartbeat_interval_ms = 500;
  int heartbeat_timeout_ms = 5000;  // a silent peer is dropped after this (a frame in flight does not count as traffic: keep it above the longest transfer)
  int linger_ms = 2000;              // bounded: pending messages get this long at close
  int send_timeout_ms = 30000;       // a blocked send (full pipe) fails after this
  int high_water_mark = 64;          // messages, each way
  std::int64_t max_message_bytes = std::int64_t(1) << 31;  // larger inbound messages drop the connection
  // CURVE (curve.hpp). Router: a CURVE server with a ZAP handler admitting only these clients.
  // Dealer: a CURVE client; when not given, the keys named by the environment
  // (curve::client_from_environment), else a plain connection.
  std::optional<curve::Server> curve_server;
  std::optional<curve::Client> curve_client;
};

// One received frame whose bytes are 8-byte aligned (misaligned small frames are copied:
// reading doubles from them would be undefined behaviour).
class Frame {
 public:
  Frame() = default;
  explicit Frame(zmq::message_t&& m);
  std::span<const std::byte> bytes() const;
  std::size_t size() const { return size_; }

 private:
  zmq::message_t msg_;
  std::size_t size_ = 0;
  std::unique_ptr<std::max_align_t[]> copy_;
};

// Hands a finished FlatBuffers buffer to ZeroMQ without copying; freed on libzmq's thread.
zmq::message_t zero_copy(flatbuffers::DetachedBuffer&& buf);

// Watches one socket's disconnect events through the plain socket monitor.
class DisconnectMonitor {
 public:
  DisconnectMonitor(zmq::context_t& ctx, zmq::socket_t& s, const std::string& tag);
  // Drain pending events; true if any peer disconnected since the last call.
  bool poll_disconnected();
  zmq::socket_t& socket() { return pair_; }

 private:
  zmq::socket_t pair_;
};

struct Incoming {
  std::string peer;  // routing id (ROUTER) or "coupler" (DEALER)
  Frame frame;
};

// Wait result: a message, a disconnect, a timeout (neither), or an interrupt (signal flag).
struct WaitResult {
  std::optional<Incoming> message;
  bool disconnected = false;
};

// The endpoint to bind for a configured one: "ipc://@*" becomes a fresh abstract-namespace socket
// name (unique per process and call); anything else is returned unchanged.
std::string concrete_endpoint(const std::string& endpoint);

class Router {
 public:
  Router(zmq::context_t& ctx, const std::string& endpoint, const Options& opt);
  ~Router();
  const std::string& endpoint() const { return endpoint_; }  // as bound (wildcard port resolved)
  WaitResult wait(std::chrono::milliseconds timeout);
  // False if the peer is unknown or gone (ROUTER_MANDATORY); throws on other errors.
  bool send(const std::string& peer, zmq::message_t&& msg);
  bool send(const std::string& peer, flatbuffers::DetachedBuffer&& buf) { return send(peer, zero_copy(std::move(buf))); }
  bool poll_disconnected() { return monitor_->poll_disconnected(); }
  void close(int linger_ms);
  bool authenticated() const { return bool(zap_); }  // CURVE server

 private:
  // With CURVE: false (message dropped, reported once) when the routing id claims another name
  // than the one the connection's key authenticated (ZAP User-Id).
  bool admit(const std::string& peer, const zmq::message_t& body);
  std::unique_ptr<curve::ZapHandler> zap_;  // outlives the socket
  zmq::socket_t sock_;
  std::unique_ptr<DisconnectMonitor> monitor_;
  std::string endpoint_;
  std::vector<std::string> impostors_;
};

class Dealer {
 public:
  Dealer(zmq::context_t& ctx, const std::string& endpoint, const std::string& identity, const Options& opt);
  ~Dealer();
  WaitResult wait(std::chrono::milliseconds timeout);
  void send(zmq::message_t&& msg);
  void send(flatbuffers::DetachedBuffer&& buf) { send(zero_copy(std::move(buf))); }
  void close(int linger_ms);

 private:
  zmq::socket_t sock_;
  std::unique_ptr<DisconnectMonitor> monitor_;
  std::string endpoint_;
};

}  // namespace fsi::transport
