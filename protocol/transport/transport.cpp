#include "transport.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstring>
#include <iostream>

#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "trace.hpp"

namespace fsi::transport {

Frame::Frame(zmq::message_t&& m) : msg_(std::move(m)), size_(msg_.size()) {
  // Small messages live inside the zmq_msg_t itself (they move with it) and may sit at
  // addresses not aligned to 8 bytes (platform-notes): copy those into an aligned buffer.
  const auto addr = reinterpret_cast<std::uintptr_t>(msg_.data());
  if (size_ < 256 || addr % alignof(double) != 0) {
    copy_.reset(new std::max_align_t[size_ / sizeof(std::max_align_t) + 1]);
    std::memcpy(copy_.get(), msg_.data(), size_);
    if (size_ >= 256) trace::mark("t.frame_copied", 0, 0, size_);  // a misaligned large frame costs a copy
  }
}

std::span<const std::byte> Frame::bytes() const {
  const void* p = copy_ ? static_cast<const void*>(copy_.get()) : msg_.data();
  return {static_cast<const std::byte*>(p), size_};
}

zmq::message_t zero_copy(flatbuffers::DetachedBuffer&& buf) {
  auto* owned = new flatbuffers::DetachedBuffer(std::move(buf));
  return zmq::message_t(
      owned->data(), owned->size(),
      [](void*, void* hint) { delete static_cast<flatbuffers::DetachedBuffer*>(hint); }, owned);
}

static std::string unique_monitor_address(const std::string& tag) {
  static std::atomic<unsigned> counter{0};
  return "inproc://fsi-monitor-" + tag + "-" + std::to_string(counter++);
}

DisconnectMonitor::DisconnectMonitor(zmq::context_t& ctx, zmq::socket_t& s, const std::string& tag) {
  const std::string addr = unique_monitor_address(tag);
  if (zmq_socket_monitor(s.handle(), addr.c_str(), ZMQ_EVENT_DISCONNECTED) != 0)
    throw TransportError(std::string("zmq_socket_monitor failed: ") + zmq_strerror(zmq_errno()));
  pair_ = zmq::socket_t(ctx, zmq::socket_type::pair);
  pair_.set(zmq::sockopt::linger, 0);
  pair_.connect(addr);
}

bool DisconnectMonitor::poll_disconnected() {
  bool any = false;
  for (;;) {
    zmq::message_t ev;
    auto r = pair_.recv(ev, zmq::recv_flags::dontwait);
    if (!r) break;
    if (ev.size() >= 2) {
      std::uint16_t id;
      std::memcpy(&id, ev.data(), 2);
      if (id == ZMQ_EVENT_DISCONNECTED) any = true;
    }
    // second frame: the address
    if (ev.more()) {
      zmq::message_t addr;
      (void)pair_.recv(addr, zmq::recv_flags::dontwait);
    }
  }
  return any;
}

static void common_options(zmq::socket_t& s, const Options& o) {
  s.set(zmq::sockopt::heartbeat_ivl, o.heartbeat_interval_ms);
  s.set(zmq::sockopt::heartbeat_timeout, o.heartbeat_timeout_ms);
  s.set(zmq::sockopt::heartbeat_ttl, o.heartbeat_timeout_ms);
  s.set(zmq::sockopt::linger, o.linger_ms);
  s.set(zmq::sockopt::sndtimeo, o.send_timeout_ms);
  s.set(zmq::sockopt::sndhwm, o.high_water_mark);
  s.set(zmq::sockopt::rcvhwm, o.high_water_mark);
  s.set(zmq::sockopt::maxmsgsize, o.max_message_bytes);
}

// Poll the data socket and the monitor; EINTR is a timeout (the caller checks its signal flag).
[[maybe_unused]] static int poll2(zmq::socket_t& a, zmq::socket_t& b, std::chrono::milliseconds timeout) {
  zmq::pollitem_t items[] = {{a.handle(), 0, ZMQ_POLLIN, 0}, {b.handle(), 0, ZMQ_POLLIN, 0}};
  try {
    zmq::poll(items, 2, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return 0;
    throw;
  }
  return (items[0].revents & ZMQ_POLLIN ? 1 : 0) | (items[1].revents & ZMQ_POLLIN ? 2 : 0);
}

// Wait for the first frame of the next message on `s`: a blocking receive bounded by `timeout`
// (ZMQ_RCVTIMEO), which wakes as soon as a message arrives and costs fewer system calls per
// message than polling the data socket and the monitor together (a poll of two sockets added
// tens of microseconds per hop on this machine, docs/bench-transport.md). The monitor is
// drained only when nothing arrived, so a disconnect is still seen within one timeout slice.
// EINTR is a timeout (the caller checks its signal flag).
static bool receive_first(zmq::socket_t& s, zmq::message_t& m, std::chrono::milliseconds timeout) {
  try {
    s.set(zmq::sockopt::rcvtimeo, int(std::max<std::int64_t>(0, timeout.count())));
    return bool(s.recv(m, zmq::recv_flags::none));
  } catch (const zmq::error_t& e) {
    if (e.num() == EINTR) return false;
    throw;
  }
}

// "ipc://@*": a Linux abstract-namespace socket with a name unique to this process (libzmq's own
// "ipc://*" creates a file relative to the working directory). No file is left behind, and the
// name is chosen like a tcp "*" port: the bound endpoint is read back with last_endpoint.
std::string concrete_endpoint(const std::string& endpoint) {
  if (endpoint != "ipc://@*") return endpoint;
  static std::atomic<unsigned> counter{0};
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return "ipc://@fsi-coupler-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" +
         std::to_string(static_cast<unsigned long long>(now) % 1000000007ULL);
}

Router::Router(zmq::context_t& ctx, const std::string& endpoint_in, const Options& opt)
    : sock_(ctx, zmq::socket_type::router) {
  const std::string endpoint = concrete_endpoint(endpoint_in);
  common_options(sock_, opt);
  sock_.set(zmq::sockopt::router_mandatory, 1);
  if (opt.curve_server) {
    zap_ = std::make_unique<curve::ZapHandler>(ctx, opt.curve_server->clients);  // before the bind
    curve::configure_server(sock_, *opt.curve_server);
  }
  monitor_ = std::make_unique<DisconnectMonitor>(ctx, sock_, "router");
  try {
    sock_.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw TransportError("cannot bind the coupler on '" + endpoint + "': " + e.what() +
                         " (use a free port, tcp://127.0.0.1:* for any free port, or ipc://@* for a fresh local socket)");
  }
  endpoint_ = sock_.get(zmq::sockopt::last_endpoint);
}

Router::~Router() { close(0); }

// Stop the socket's monitor before closing the monitor's PAIR end and then the socket. Closing
// the PAIR while the monitor was still attached made libzmq 4.3.4 lose, now and then (about 1 run
// in 60 of tests/coupler/test_participant_output), the last message sent just before the close:
// the coupler's FinalizeAck to the second participant, which then timed out.
static void stop_monitor(zmq::socket_t& s) { zmq_socket_monitor(s.handle(), nullptr, 0); }

// Router and Dealer alike: the linger, the monitor stopped before the socket closes.
static void close_socket(zmq::socket_t& s, std::unique_ptr<DisconnectMonitor>& monitor, int linger_ms) {
  if (!s) return;
  s.set(zmq::sockopt::linger, linger_ms);
  stop_monitor(s);
  monitor.reset();
  s.close();
}

void Router::close(int linger_ms) { close_socket(sock_, monitor_, linger_ms); }

WaitResult Router::wait(std::chrono::milliseconds timeout) {
  WaitResult r;
  zmq::message_t id, body;
  if (!receive_first(sock_, id, timeout)) {
    r.disconnected = monitor_->poll_disconnected();
    return r;
  }
  {
    std::string peer(static_cast<const char*>(id.data()), id.size());
    if (!id.more()) return r;  // malformed multipart: ignore
    (void)sock_.recv(body, zmq::recv_flags::none);
    while (body.more()) {  // extra frames are not part of the protocol: drop them, keep the first
      zmq::message_t extra;
      (void)sock_.recv(extra, zmq::recv_flags::none);
      if (!extra.more()) break;
    }
    if (!admit(peer, body)) return r;
    r.message = Incoming{std::move(peer), Frame(std::move(body))};
  }
  return r;
}

bool Router::admit(const std::string& peer, const zmq::message_t& body) {
  if (!zap_) return true;
  const char* user = zmq_msg_gets(body.handle(), "User-Id");
  const std::string name = user ? user : "";
  if (!name.empty() && (peer == name || peer.rfind(name + "/", 0) == 0)) return true;
  if (impostors_.size() < 64 && std::find(impostors_.begin(), impostors_.end(), peer) == impostors_.end()) {
    impostors_.push_back(peer);
    std::cerr << "coupler: dropped messages from connection '" << peer << "': its CURVE key authenticates '" << name
              << "', not the participant its routing id names\n";
  }
  return false;
}

bool Router::send(const std::string& peer, zmq::message_t&& msg) {
  try {
    zmq::message_t id(peer.data(), peer.size());
    if (!sock_.send(id, zmq::send_flags::sndmore)) return false;
    return bool(sock_.send(msg, zmq::send_flags::none));
  } catch (const zmq::error_t& e) {
    if (e.num() == EHOSTUNREACH) return false;
    throw TransportError("send to '" + peer + "' failed: " + e.what());
  }
}

Dealer::Dealer(zmq::context_t& ctx, const std::string& endpoint, const std::string& identity, const Options& opt)
    : sock_(ctx, zmq::socket_type::dealer), endpoint_(endpoint) {
  common_options(sock_, opt);
  sock_.set(zmq::sockopt::routing_id, identity);
  curve::Client keys;
  try {
    if (opt.curve_client) keys = *opt.curve_client;
    if (opt.curve_client || curve::client_from_environment(keys)) curve::configure_client(sock_, keys);
  } catch (const curve::KeyError& e) {
    throw TransportError(std::string("cannot connect to the coupler at '") + endpoint + "': " + e.what());
  }
  monitor_ = std::make_unique<DisconnectMonitor>(ctx, sock_, "dealer");
  try {
    sock_.connect(endpoint);
  } catch (const zmq::error_t& e) {
    throw TransportError("cannot connect to the coupler at '" + endpoint + "': " + e.what());
  }
}

Dealer::~Dealer() { close(0); }

void Dealer::close(int linger_ms) { close_socket(sock_, monitor_, linger_ms); }

WaitResult Dealer::wait(std::chrono::milliseconds timeout) {
  WaitResult r;
  zmq::message_t body;
  if (!receive_first(sock_, body, timeout)) {
    r.disconnected = monitor_->poll_disconnected();
    return r;
  }
  {
    while (body.more()) {
      zmq::message_t extra;
      (void)sock_.recv(extra, zmq::recv_flags::none);
      if (!extra.more()) break;
    }
    r.message = Incoming{"coupler", Frame(std::move(body))};
  }
  return r;
}

void Dealer::send(zmq::message_t&& msg) {
  try {
    if (!sock_.send(msg, zmq::send_flags::none))
      throw TransportError("send to the coupler at '" + endpoint_ + "' timed out (coupler not reading)");
  } catch (const zmq::error_t& e) {
    throw TransportError("send to the coupler at '" + endpoint_ + "' failed: " + e.what());
  }
}

}  // namespace fsi::transport

// ---- getpid without a system call ----------------------------------------------------------
// libzmq 4.3.4 calls getpid() on every mailbox signal and wait to notice a fork (signaler.cpp),
// and glibc ≥ 2.25 no longer caches the PID: about 15 real system calls per coupling iteration in
// the coupler and 5–8 in each participant, 2.5–4 µs each on these paravirtualised VMs
// (docs/fsi.md §5.3). Defining getpid here, in every binary that links the transport, makes the
// shared libraries' calls resolve to this cached copy; a fork refreshes it in the child
// (pthread_atfork), so libzmq's fork detection still works. glibc's own internal calls
// (posix_spawn, system) use its private alias and are unaffected.
namespace {
std::atomic<pid_t> g_cached_pid{0};
void refresh_cached_pid() noexcept { g_cached_pid.store(pid_t(::syscall(SYS_getpid)), std::memory_order_relaxed); }
[[maybe_unused]] const int g_pid_cache_installed = [] {
  refresh_cached_pid();
  return ::pthread_atfork(nullptr, nullptr, refresh_cached_pid);
}();
}  // namespace

extern "C" pid_t getpid() noexcept {
  pid_t p = g_cached_pid.load(std::memory_order_relaxed);
  if (p == 0) {  // called before this file's static initialisation
    p = pid_t(::syscall(SYS_getpid));
    g_cached_pid.store(p, std::memory_order_relaxed);
  }
  return p;
}
