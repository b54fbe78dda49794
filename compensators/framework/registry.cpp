#include "shakearray/compensators/framework/registry.hpp"

#include <algorithm>
#include <stdexcept>

namespace shakearray {

void CompensatorRegistry::add(CompensatorEntry entry) {
  for (const auto& e : entries_)
    if (e.name == entry.name) throw std::invalid_argument("compensator '" + entry.name + "' is registered twice");
  if (entry.name == "none") throw std::invalid_argument("compensator name 'none' is reserved (no compensator)");
  entries_.push_back(std::move(entry));
}

std::string CompensatorRegistry::known_names() const {
  std::string s;
  for (const auto& e : entries_) s += (s.empty() ? "" : ", ") + e.name;
  return s;
}

const CompensatorEntry& CompensatorRegistry::entry(const std::string& name) const {
  const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const auto& e) { return e.name == name; });
  if (it == entries_.end())
    throw std::invalid_argument("unknown compensator '" + name + "' (known: none, " + known_names() +
                                "; your own loads as a plugin, --plugin FILE: docs/plugins.md)");
  return *it;
}

std::unique_ptr<Compensator> CompensatorRegistry::create(const std::string& name, const ParamMap& params,
                                                         const CompensatorContext& ctx) const {
  const CompensatorEntry& e = entry(name);
  if (!e.needs_hydraulic_model.empty() && ctx.model && ctx.model->lti)
    throw std::invalid_argument("compensator '" + name + "' needs the hydraulic table model (" +
                                e.needs_hydraulic_model + "), but table.model = \"" + ctx.model->lti->model +
                                "\" is a black box; drive iteration, aic and compensators that need no model run on it");
  std::unique_ptr<Compensator> c = e.make(params, ctx);
  require_measured(*c, name, ctx);
  return c;
}

void require_measured(const Compensator& c, const std::string& name, const CompensatorContext& ctx) {
  for (const std::string& sig : c.required_signals()) {
    if (sig.rfind("measured_", 0) != 0) continue;  // references and the TVC drive always exist
    const std::string what = sig.substr(9);
    if (std::find(ctx.measured.begin(), ctx.measured.end(), what) == ctx.measured.end()) {
      std::string list;
      for (const auto& m : ctx.measured) list += (list.empty() ? "" : ", ") + ("\"" + m + "\"");
      throw std::invalid_argument("compensator '" + name + "' needs the " + sig +
                                  " signal, but the loop does not measure " + what + " (sensors.measured = [" + list +
                                  "])");
    }
  }
}

CompensatorRegistry builtin_registry() {
  CompensatorRegistry r;
  register_builtin_compensators(r);
  return r;
}

}  // namespace shakearray
