#include "core/config.hpp"
#include "core/scheme.hpp"

#include "fsi/mapping/interface_mapping.hpp"
#include <fsi/acceleration/acceleration.hpp>

#include <filesystem>

namespace fsi::coupler {

SchemeKind parse_scheme(const std::string& s) {
  if (s == "explicit-serial") return SchemeKind::ExplicitSerial;
  if (s == "explicit-parallel") return SchemeKind::ExplicitParallel;
  if (s == "implicit-serial") return SchemeKind::ImplicitSerial;
  if (s == "implicit-parallel") return SchemeKind::ImplicitParallel;
  throw std::invalid_argument("unknown scheme '" + s + "'");
}

bool is_local_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string rest = endpoint.substr(6);
  const std::string host = rest.substr(0, rest.rfind(':'));
  return host == "127.0.0.1" || host == "localhost" || host == "[::1]";
}

transport::curve::Server curve_server(const Security& s) {
  transport::curve::Server out;
  out.secret_key = s.server_secret_key;
  for (const auto& c : s.clients) out.clients[c.public_key] = c.name;
  return out;
}

namespace {
namespace curve = transport::curve;

// A key file named by `key` in table `t`: resolved against the scene's directory, read, checked.
std::string key_file(const scene::Table& t, const std::string& key, const std::string& what, std::string& key_out) {
  const std::string given = t.string(key);
  std::filesystem::path p(given);
  if (p.is_relative()) p = std::filesystem::path(t.file()).parent_path() / p;
  try {
    key_out = curve::read_key_file(p.string(), what);
  } catch (const curve::KeyError& e) {
    t.fail(key, e.what());
  }
  return p.lexically_normal().string();
}

Security read_security(const scene::Table& t, const std::string& fluid, const std::string& structure) {
  if (!curve::available())
    t.fail("server_secret_key_file", "this libzmq was built without CURVE (zmq_has(\"curve\") is false): install a libzmq "
                                     "built with libsodium, or remove [coupling.security] and bind to tcp://127.0.0.1:*");
  Security s;
  s.server_secret_key_file = key_file(t, "server_secret_key_file", "coupler secret", s.server_secret_key);
  s.server_public_key_file = key_file(t, "server_public_key_file", "coupler public", s.server_public_key);
  if (curve::public_of(s.server_secret_key) != s.server_public_key)
    t.fail("server_public_key_file", "'" + s.server_public_key_file + "' is not the public key of '" + s.server_secret_key_file +
                                         "' (a key pair from another fsi-keygen run?); use the pair fsi-keygen wrote together");
  for (const std::string& name : {fluid, structure}) {
    const auto pt = t.sub_opt(name);
    if (!pt)
      t.fail(name, "[coupling.security] needs a table [coupling.security." + name + "] with public_key_file (and secret_key_file " +
                       "where the launcher starts '" + name + "')");
    Security::Client c;
    c.name = name;
    c.public_key_file = key_file(*pt, "public_key_file", "participant public", c.public_key);
    if (pt->has("secret_key_file")) {
      std::string secret;
      c.secret_key_file = key_file(*pt, "secret_key_file", "participant secret", secret);
      if (curve::public_of(secret) != c.public_key)
        pt->fail("public_key_file", "'" + c.public_key_file + "' is not the public key of '" + c.secret_key_file +
                                        "'; use the pair fsi-keygen wrote together");
    }
    if (c.public_key == s.server_public_key)
      pt->fail("public_key_file", "participant '" + name + "' has the coupler's key; give each process its own key pair");
    for (const auto& other : s.clients)
      if (other.public_key == c.public_key)
        pt->fail("public_key_file", "participants '" + other.name + "' and '" + name + "' have the same key; give each its own pair");
    s.clients.push_back(c);
    pt->finish();
  }
  t.finish();
  return s;
}
}  // namespace

CouplerConfig read_config(const scene::Table& t) {
  CouplerConfig c;
  const std::string scheme = t.string_or("scheme", "explicit-serial", scheme_names());
  c.scheme = parse_scheme(scheme);
  c.endpoint = t.string_or("endpoint", c.endpoint);
  if (c.endpoint.rfind("tcp://", 0) != 0 && c.endpoint.rfind("ipc://", 0) != 0)
    t.fail("endpoint", "'" + c.endpoint + "' is not a ZeroMQ endpoint; accepted: tcp://HOST:PORT, tcp://HOST:*, ipc://PATH, ipc://@NAME, ipc://@* (a fresh local socket)");
  c.fluid = t.string_or("fluid", c.fluid);
  c.structure = t.string_or("structure", c.structure);
  if (c.fluid == c.structure) t.fail("structure", "the fluid and the structure participant need different names");
  if (auto sec = t.sub_opt("security")) c.security = read_security(*sec, c.fluid, c.structure);
  if (!c.security && !is_local_endpoint(c.endpoint))
    // Loopback only unless authenticated: anyone who can reach a non-loopback port could join.
    t.fail("endpoint", "'" + c.endpoint + "' is not a loopback address; a non-loopback endpoint needs CURVE authentication: " +
                           "add [coupling.security] with the key files (make them with `fsi-keygen keys coupler " + c.fluid +
                           " " + c.structure + "`, see docs/reliability.md); accepted without it: tcp://127.0.0.1:PORT, " +
                           "tcp://127.0.0.1:*, ipc://PATH");
  const bool has_w = t.has("windows"), has_e = t.has("end_time_s");
  if (has_w == has_e) t.fail(has_w ? "end_time_s" : "windows", "give exactly one of 'windows' (count) and 'end_time_s' (seconds)");
  if (has_w) c.windows = unsigned(t.integer("windows", scene::Range::at_least(1)));
  if (has_e) c.end_time_s = t.number("end_time_s", scene::Range::positive());
  if (t.has("substeps")) c.substeps = unsigned(t.integer("substeps", scene::Range::at_least(1)));
  c.mapping = t.string_or("mapping", c.mapping, MappingRegistry::instance().names());
  c.window_timeout_s = t.number_or("window_timeout_s", c.window_timeout_s, scene::Range::positive());
  c.handshake_timeout_s = t.number_or("handshake_timeout_s", c.handshake_timeout_s, scene::Range::positive());
  c.heartbeat_timeout_s = t.number_or("heartbeat_timeout_s", c.heartbeat_timeout_s, scene::Range::between(0.1, 60));
  c.finalize_timeout_s = t.number_or("finalize_timeout_s", c.finalize_timeout_s, scene::Range::positive());
  c.max_message_mb = t.number_or("max_message_mb", c.max_message_mb, scene::Range::between(0.001, 2047));
  c.tolerance = t.number_or("tolerance", c.tolerance, scene::Range{0.0, 1.0, true, false});
  c.velocity_tolerance_m_s = t.number_or("velocity_tolerance_m_s", c.velocity_tolerance_m_s, scene::Range::non_negative());
  c.extrapolation = t.string_or("extrapolation", c.extrapolation, {"none", "linear"});
  if (c.scheme == SchemeKind::ImplicitParallel)
    for (const char* k : {"velocity_tolerance_m_s", "extrapolation"})
      if (t.has(k)) t.fail(k, std::string("'") + k + "' is implemented for scheme = \"implicit-serial\" only; remove it");
  c.max_iterations = unsigned(t.integer_or("max_iterations", c.max_iterations, scene::Range::between(1, 1000)));
  c.checkpoint_every = unsigned(t.integer_or("checkpoint_every", 0, scene::Range::between(0, 1e9)));
  if (auto a = t.sub_opt("acceleration")) {  // read (and finished) by its library, the one owner of its keys
    const acceleration::SceneSettings s = acceleration::read_scene(*a);
    c.acceleration = s.type;
    c.relaxation = s.options.relaxation;
    c.reused_windows = s.options.reused_windows;
    c.max_columns = s.options.max_columns;
    c.filter = std::string(acceleration::to_string(s.options.filter));
    c.filter_limit = s.options.filter_limit;
  }
  if (c.scheme == SchemeKind::ExplicitSerial || c.scheme == SchemeKind::ExplicitParallel)
    for (const char* k : {"tolerance", "velocity_tolerance_m_s", "extrapolation", "max_iterations", "acceleration"})
      if (t.has(k)) t.fail(k, std::string("'") + k + "' is for implicit schemes; set scheme = \"implicit-serial\" or remove it");
  t.finish();
  return c;
}

}  // namespace fsi::coupler
