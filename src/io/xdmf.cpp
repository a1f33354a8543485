// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/io/xdmf.hpp>

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace amalgam {

namespace {

std::string xmlEscape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        default: out += c;
        }
    }
    return out;
}

std::string stemOf(const std::string& file) {
    auto dot = file.rfind('.');
    return dot == std::string::npos ? file : file.substr(0, dot);
}

void dataItem(std::ostringstream& o, const std::string& pad, const XdmfStep& s, const OutputDataset& d) {
    o << pad << "<DataItem Dimensions=\"" << s.record.n_particles;
    if (d.components > 1) o << ' ' << d.components;
    o << "\" NumberType=\"" << (d.number == NumberType::Float ? "Float" : "Int") << "\" Precision=\""
      << d.precision << "\" Format=\"HDF\">" << xmlEscape(s.record.file) << ":/" << xmlEscape(d.name)
      << "</DataItem>\n";
}

} // namespace

std::string formatExactDouble(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.15g", v);
    if (std::strtod(buf, nullptr) != v) std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

std::string xdmfGrid(const XdmfStep& s, int indent) {
    const std::string p0(static_cast<std::size_t>(indent), ' ');
    const std::string p1 = p0 + "  ", p2 = p1 + "  ";
    std::ostringstream o;
    o << p0 << "<Grid Name=\"" << xmlEscape(stemOf(s.record.file)) << "\" GridType=\"Uniform\">\n";
    o << p1 << "<Time Value=\"" << formatExactDouble(s.record.time) << "\"/>\n";
    o << p1 << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << s.record.n_particles
      << "\" NodesPerElement=\"1\"/>\n";
    for (const auto& d : s.layout.datasets) {
        if (d.name != "x") continue;
        o << p1 << "<Geometry GeometryType=\"XYZ\">\n";
        dataItem(o, p2, s, d);
        o << p1 << "</Geometry>\n";
    }
    for (const auto& d : s.layout.datasets) {
        if (d.name == "x") continue;
        o << p1 << "<Attribute Name=\"" << xmlEscape(d.name) << "\" AttributeType=\"" << d.xdmf_type
          << "\" Center=\"Node\">\n";
        dataItem(o, p2, s, d);
        o << p1 << "</Attribute>\n";
    }
    o << p0 << "</Grid>\n";
    return o.str();
}

std::string xdmfStepDocument(const XdmfStep& s) {
    std::ostringstream o;
    o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"2.0\">\n  <Domain>\n";
    o << xdmfGrid(s, 4);
    o << "  </Domain>\n</Xdmf>\n";
    return o.str();
}

std::string xdmfMasterDocument(const std::vector<XdmfStep>& steps, const std::string& name) {
    std::ostringstream o;
    o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"2.0\">\n  <Domain>\n";
    o << "    <Grid Name=\"" << xmlEscape(name) << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& s : steps) o << xdmfGrid(s, 6);
    o << "    </Grid>\n  </Domain>\n</Xdmf>\n";
    return o.str();
}

} // namespace amalgam
