// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/io/output_layout.hpp>
#include <amalgam/particles/particles.hpp>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace amalgam {

namespace {

struct FieldSpec {
    const char* name;
    std::vector<std::string> sources;
    const char* description; //!< nullptr: take it from the Particles table
};

const std::vector<FieldSpec>& fieldSpecs() {
    static const std::vector<FieldSpec> specs = {
        {"x", {"x", "y", "z"}, "position (x, y, z; z = 0 in 2D)"},
        {"v", {"vx", "vy", "vz"}, "velocity (x, y, z)"},
        {"a", {"ax", "ay", "az"}, "acceleration (x, y, z)"},
        {"rho", {"rho"}, nullptr},
        {"p", {"p"}, nullptr},
        {"drho", {"drho"}, nullptr},
        {"m", {"m"}, nullptr},
        {"id", {"id"}, nullptr},
        {"kind", {"kind"}, nullptr},
        {"material", {"material"}, nullptr},
        // solid module (fields exist when a material is a solid)
        {"stress", {"sxx", "sxy", "sxz", "syy", "syz", "szz"},
         "deviatoric stress s (xx xy xz yy yz zz; the Cauchy stress is -p I + s)"},
        {"eps_p", {"eps_p"}, nullptr},
        {"yielded", {"yielded"}, nullptr},
    };
    return specs;
}

} // namespace

std::vector<std::string> outputFieldNames() {
    std::vector<std::string> out;
    for (const auto& s : fieldSpecs()) out.emplace_back(s.name);
    return out;
}

std::string xdmfAttributeType(const std::string& name, int components) {
    if (components == 3) return "Vector";
    if (components == 6) return "Tensor6";
    if (name == "id") return "GlobalId";
    return "Scalar";
}

std::string outputStem(const std::string& prefix, long index) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "_%06ld", index);
    return prefix + buf;
}

OutputLayout makeOutputLayout(const Config& cfg) {
    Particles tables; // only for the field tables (units, descriptions, types)
    tables.solid_enabled = true; // list the module fields too
    const auto reals = tables.realFields();
    const auto ints = tables.intFields();
    const int fprec = cfg.output.precision == OutputPrecision::Float32 ? 4 : 8;

    std::vector<std::string> wanted{"x"};
    for (const auto& f : cfg.output.fields) {
        const auto& specs = fieldSpecs();
        if (std::none_of(specs.begin(), specs.end(), [&](const FieldSpec& s) { return f == s.name; })) {
            std::string names;
            for (const auto& s : specs) names += std::string(names.empty() ? "" : ", ") + s.name;
            throw std::invalid_argument("output.fields: unknown field '" + f + "' (known: " + names + ")");
        }
        if (std::find(wanted.begin(), wanted.end(), f) == wanted.end()) wanted.push_back(f);
    }

    OutputLayout layout;
    layout.dim = cfg.domain.dim;
    for (const auto& w : wanted) {
        const FieldSpec& spec = *std::find_if(fieldSpecs().begin(), fieldSpecs().end(),
                                              [&](const FieldSpec& s) { return w == s.name; });
        OutputDataset d;
        d.name = spec.name;
        d.sources = spec.sources;
        d.components = static_cast<int>(spec.sources.size());
        const std::string& src = spec.sources.front();
        bool found = false;
        for (const auto& r : reals) {
            if (src != r.name) continue;
            d.unit = r.unit;
            d.description = spec.description ? spec.description : r.description;
            d.number = NumberType::Float;
            d.precision = fprec;
            found = true;
        }
        for (const auto& i : ints) {
            if (src != i.name) continue;
            d.unit = "1";
            d.description = spec.description ? spec.description : i.description;
            d.number = NumberType::Int;
            d.precision = i.data64 ? 8 : 4;
            found = true;
        }
        if (!found) throw std::logic_error("output field '" + w + "': no Particles field '" + src + "'");
        d.xdmf_type = d.name == "x" ? std::string() : xdmfAttributeType(d.name, d.components);
        layout.datasets.push_back(std::move(d));
    }
    return layout;
}

} // namespace amalgam
