// The priors file of `brachio identify --priors FILE` (identify.h).

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "common/yaml_io.h"
#include "brachio/common/error.h"
#include "brachio/ident/identify.h"
#include "brachio/model/model_io.h"

namespace brachio::ident {

namespace {

constexpr double kNotGiven = std::numeric_limits<double>::quiet_NaN();

Unit UnitOf(const std::string& name) {
  const model::ParameterField* f = model::FindParameterField(name);
  return f ? f->unit : Unit::kDimensionless;
}

// The file's one description: per fittable parameter a prior {value, sigma} under `priors` and a
// value under `fixed` (read beside the field mechanism: a bare quantity per key), each optional;
// NaN where the file gives none.
struct PriorsDescription {
  std::vector<double> value, sigma;
  PriorsDescription()
      : value(FittableParameters().size(), kNotGiven), sigma(FittableParameters().size(), kNotGiven) {}

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    const std::vector<std::string>& names = FittableParameters();
    v.Group("priors", "what is known of fitted parameters before the fit (a weighed mass, a datasheet inertia)", [&] {
      for (std::size_t i = 0; i < names.size(); ++i) {
        const Unit unit = UnitOf(names[i]);
        v.Group(names[i].c_str(), "a prior on this parameter (it must be fitted)", [&] {
          v.Quantity("value", self.value[i], unit, Bounds::Any(), "the prior's value");
          v.Quantity("sigma", self.sigma[i], unit, Bounds::Positive(), "its standard deviation");
        }, true);
      }
    }, true);
    v.Group("fixed", "parameters held at a value and not fitted (`NAME: VALUE`, in the parameter's unit)", [&] {
      for (const std::string& name : names)
        v.Custom(name.c_str(), "a number with the parameter's unit", "held at this value", true);
    }, true);
  }
};

}  // namespace

PriorsFile ReadPriorsFile(const std::string& path) {
  const std::string text = yaml::ReadFileText(path, "priors file");
  const YAML::Node root = yaml::Parse(text, path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML map with keys priors and fixed");
  PriorsDescription d;
  yaml::FieldReader reader(root, path, "");
  PriorsDescription::VisitFields(d, reader);
  reader.Finish();
  PriorsFile out;
  const std::vector<std::string>& names = FittableParameters();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!(root["priors"] && root["priors"][names[i]])) continue;
    const std::string field = "priors." + names[i];
    if (!std::isfinite(d.value[i])) throw InputError(path, field + ".value", "expected a finite value");
    if (!(d.sigma[i] > 0.0) || !std::isfinite(d.sigma[i]))
      throw InputError(path, field + ".sigma", "expected a standard deviation above 0");
    out.priors.push_back({names[i], d.value[i], d.sigma[i]});
  }
  const YAML::Node fixed = root["fixed"];
  for (const std::string& name : names) {
    if (!(fixed && fixed[name])) continue;
    const double value = yaml::ReadQuantity(fixed, name.c_str(), UnitOf(name), path, "fixed.");
    if (!std::isfinite(value)) throw InputError(path, "fixed." + name, "expected a finite value");
    out.fixed.push_back({name, value});
  }
  return out;
}

std::string PriorsFormatReference() {
  const PriorsDescription d;
  yaml::FieldDoc doc;
  PriorsDescription::VisitFields(d, doc);
  return yaml::ReferenceTable(doc.Rows());
}

}  // namespace brachio::ident
