// Variants registered by name and chosen from the scene, in the manner of LAMMPS styles: one
// registry per kind of thing (mapping, acceleration, coupling scheme), holding a factory per
// name. The built-in styles are given at construction, each as the `Style` its own source file
// defines; a user library adds its own with add() before the scene is read. Thread-safe; lookups
// of an unknown name throw naming every accepted one.
#pragma once
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace fsi {

// A built-in style as its own source file defines it (as a LAMMPS style is declared in its own
// file): the name a scene chooses it by and how to make one from that name and the concept's
// options. A name and a function pointer, constant-initialised, so that the concept's registry
// can list it whenever it is first made, whatever the order of the static initialisers.
template <class Product, class Options>
struct Style {
  std::string_view name;
  std::unique_ptr<Product> (*make)(std::string_view name, const Options& options);
};

// Style::make of a style class S whose base takes (name, options), as fsi::mapping::Mapping and
// fsi::acceleration::Acceleration do: `constinit const MyStyle rbf{"rbf", make_style<Rbf>};`.
template <class S, class Product, class Options>
std::unique_ptr<Product> make_style(std::string_view name, const Options& options) {
  return std::make_unique<S>(name, options);
}

template <class Factory>
class StyleRegistry {
 public:
  // `kind` names the registry in messages ("mapping", "acceleration").
  StyleRegistry(std::string kind, std::initializer_list<std::pair<const std::string, Factory>> builtin)
      : kind_(std::move(kind)), factories_(builtin) {}
  // A concept's built-in styles, each registered under its Style's name.
  template <class Product, class Options>
  StyleRegistry(std::string kind, std::initializer_list<Style<Product, Options>> builtin) : kind_(std::move(kind)) {
    for (const Style<Product, Options>& s : builtin)
      factories_.emplace(std::string(s.name), [s](const Options& o) { return s.make(s.name, o); });
  }

  // Adds a style; throws std::invalid_argument if the factory is empty or the name is taken.
  void add(const std::string& name, Factory factory) {
    if (!factory) throw std::invalid_argument("register " + kind_ + " '" + name + "': empty factory");
    std::lock_guard lock(mutex_);
    if (!factories_.emplace(name, std::move(factory)).second)
      throw std::invalid_argument("register " + kind_ + ": a style named '" + name + "' already exists");
  }

  // The factory registered as `name`; throws std::invalid_argument naming the accepted names.
  Factory find(std::string_view name) const {
    {
      std::lock_guard lock(mutex_);
      if (auto it = factories_.find(name); it != factories_.end()) return it->second;
    }
    throw std::invalid_argument(kind_ + " '" + std::string(name) + "' is unknown; accepted: " + joined_names());
  }

  std::vector<std::string> names() const {  // sorted
    std::lock_guard lock(mutex_);
    std::vector<std::string> out;
    for (const auto& entry : factories_) out.push_back(entry.first);
    return out;
  }

  std::string joined_names() const {
    std::string s;
    for (const auto& n : names()) s += (s.empty() ? "" : ", ") + n;
    return s;
  }

 private:
  std::string kind_;
  mutable std::mutex mutex_;
  std::map<std::string, Factory, std::less<>> factories_;
};

}  // namespace fsi
