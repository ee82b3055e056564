#include "report/paraview.hpp"

#include <fmt/format.h>

#include <cmath>

#include "io/atomic_path.hpp"
#include "io/hdf5_file.hpp"
#include "report/output_file.hpp"

namespace coxa::report {

namespace {

struct GridEntry {
  std::string name, group;
  std::size_t vertices = 0, triangles = 0;
  std::vector<std::string> cell_arrays;  // names of (m) float64 cell arrays in the group
};

void write_mesh(h5::File& f, const std::string& group, const std::vector<Eigen::Vector3d>& v,
                const std::vector<std::array<std::int32_t, 3>>& t) {
  std::vector<double> xyz;
  xyz.reserve(v.size() * 3);
  for (const auto& p : v) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  std::vector<std::int32_t> idx;
  idx.reserve(t.size() * 3);
  for (const auto& a : t) idx.insert(idx.end(), {a[0], a[1], a[2]});
  f.write(group + "/vertices", xyz, {v.size(), 3}, "mm");
  f.write(group + "/triangles", idx, {t.size(), 3}, "");
}

// A joint-surface pose as a triangle soup (3 vertices per triangle: fragment and fixed
// triangles move apart at the cut).
void write_soup(h5::File& f, const std::string& group, const PoseMap& m) {
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<std::int32_t, 3>> t;
  for (std::size_t e = 0; e < m.triangles.size(); ++e) {
    const auto i = static_cast<std::int32_t>(v.size());
    for (const auto& p : m.triangles[e]) v.push_back(p);
    t.push_back({i, i + 1, i + 2});
  }
  write_mesh(f, group, v, t);
  f.write(group + "/pressure_mpa", m.pressure_mpa, {m.pressure_mpa.size()}, "MPa");
  std::vector<double> moves(m.moves.begin(), m.moves.end());
  moves.resize(m.triangles.size(), 0.0);
  f.write(group + "/on_fragment", moves, {moves.size()}, "1");
}

std::string grid_xml(const GridEntry& g, const std::string& h5name, const std::string& indent,
                     const std::string& time = "") {
  std::string x = fmt::format("{}<Grid Name=\"{}\" GridType=\"Uniform\">\n", indent, g.name);
  if (!time.empty()) x += fmt::format("{}  <Time Value=\"{}\"/>\n", indent, time);
  x += fmt::format(
      "{0}  <Topology TopologyType=\"Triangle\" NumberOfElements=\"{1}\">\n"
      "{0}    <DataItem Dimensions=\"{1} 3\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">{2}:{3}/triangles</DataItem>\n"
      "{0}  </Topology>\n"
      "{0}  <Geometry GeometryType=\"XYZ\">\n"
      "{0}    <DataItem Dimensions=\"{4} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{2}:{5}/vertices</DataItem>\n"
      "{0}  </Geometry>\n",
      indent, g.triangles, h5name, g.group, g.vertices, g.group);
  for (const auto& a : g.cell_arrays)
    x += fmt::format(
        "{0}  <Attribute Name=\"{1}\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        "{0}    <DataItem Dimensions=\"{2}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{3}:{4}/{5}</DataItem>\n"
        "{0}  </Attribute>\n",
        indent, a.substr(a.rfind('/') + 1), g.triangles, h5name, a.find('/') == std::string::npos ? g.group : a.substr(0, a.rfind('/')),
        a.substr(a.rfind('/') + 1));
  return x + indent + "</Grid>\n";
}

}  // namespace

std::vector<std::filesystem::path> write_paraview(const ReportData& d,
                                                  const std::vector<TriangleMesh>& bones,
                                                  const std::filesystem::path& dir) {
  const std::string h5name = "surfaces.h5";
  std::vector<GridEntry> grids, poses;
  std::vector<std::string> pose_times;
  {
    AtomicPath target(dir / h5name);
    h5::File f = h5::File::create(target.temp());
    f.set_attr("/", "coxa_version", std::string(COXA_VERSION));
    f.set_attr("/", "content", std::string("coxa report surfaces, hip frame mm; see docs/paraview.md"));
    for (const TriangleMesh& b : bones) {
      if (b.triangles.empty()) continue;
      const std::string g = "/bones/" + b.name;
      write_mesh(f, g, b.vertices, b.triangles);
      grids.push_back(GridEntry{b.name, g, b.vertices.size(), b.triangles.size(), {}});
    }
    auto add_pose = [&](const PoseMap& m, const std::string& name) {
      const std::string g = "/joint_surface/" + name;
      write_soup(f, g, m);
      grids.push_back(GridEntry{"joint_surface_" + name, g, m.triangles.size() * 3, m.triangles.size(),
                                {"pressure_mpa", "on_fragment"}});
    };
    add_pose(d.before, "before");
    if (d.optimum) add_pose(*d.optimum, "optimum");
    if (d.sweep && d.sweep->has_fields) {
      const SweepGrid& s = *d.sweep;
      const std::size_t m = d.model.surface.size(), nl = s.lateral_deg.size();
      // One geometry (the unmoved surface, original vertices) shared by every pose.
      write_mesh(f, "/sweep_poses/surface", d.model.surface.vertices_mm, d.model.surface.triangles);
      for (std::size_t i = 0; i < s.peak_pressure_mpa.size(); ++i) {
        const std::string g = fmt::format("/sweep_poses/pose_{:05d}", i);
        std::vector<double> p(s.fields.begin() + static_cast<std::ptrdiff_t>(i * m),
                              s.fields.begin() + static_cast<std::ptrdiff_t>((i + 1) * m));
        f.write(g + "/pressure_mpa", p, {m}, "MPa");
        f.set_attr(g, "anterior_deg", s.anterior_deg[i / nl]);
        f.set_attr(g, "lateral_deg", s.lateral_deg[i % nl]);
        GridEntry e{fmt::format("pose_{:05d}_ant_{:g}_lat_{:g}", i, s.anterior_deg[i / nl], s.lateral_deg[i % nl]),
                    "/sweep_poses/surface", d.model.surface.vertices_mm.size(), m, {g + "/pressure_mpa"}};
        poses.push_back(e);
        pose_times.push_back(std::to_string(i));
      }
    }
    f.close();
    target.commit();
  }
  std::vector<std::filesystem::path> written{dir / h5name};
  std::string x =
      "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
      "    <Grid Name=\"coxa\" GridType=\"Collection\" CollectionType=\"Spatial\">\n";
  for (const auto& g : grids) x += grid_xml(g, h5name, "      ");
  x += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  write_file_atomic(dir / "surfaces.xdmf", x);
  written.push_back(dir / "surfaces.xdmf");
  if (!poses.empty()) {
    std::string t =
        "<?xml version=\"1.0\" ?>\n<!-- one time step per sweep pose, anterior-major (t = ia * nl + il);"
        " the grid names carry the angles -->\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
        "    <Grid Name=\"sweep_poses\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t i = 0; i < poses.size(); ++i) t += grid_xml(poses[i], h5name, "      ", pose_times[i]);
    t += "    </Grid>\n  </Domain>\n</Xdmf>\n";
    write_file_atomic(dir / "sweep_poses.xdmf", t);
    written.push_back(dir / "sweep_poses.xdmf");
  }
  return written;
}

}  // namespace coxa::report
