// CGAL's mean-curvature-flow skeleton (Tagliasacchi et al. 2012) with its
// default parameters, as the peer that `cargo xtask bench --peers` runs
// beside rbfskel. Each run is its own process, so the benchmark sees the
// whole cost (reading, skeleton, writing) the way a user would.
//
// Build (what the xtask does, into target/bench/peers/cgal_mcf):
//   apt-get install -y libcgal-dev libeigen3-dev     # Debian 12: CGAL 5.5
//   g++ -O2 -std=c++17 -DNDEBUG -I/usr/include/eigen3 \
//       xtask/peers/cgal_mcf.cpp -o cgal_mcf -lgmp -lmpfr
//
// Usage: cgal_mcf MESH SKELETON.obj
//   MESH: anything CGAL::Polygon_mesh_processing::IO::read_polygon_mesh
//   reads (OFF, OBJ, PLY ASCII and binary, STL, ...). The skeleton is written
//   as OBJ `v` and `l` lines, which `rbfskel eval` reads. The last line on
//   stdout is `cgal_mcf key=value ...`, the driver's own timings, which the
//   xtask parses; failures go to stderr with a nonzero exit.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mean_curvature_flow_skeletonization.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Skeletonization = CGAL::Mean_curvature_flow_skeletonization<Mesh>;
using Skeleton = Skeletonization::Skeleton;

static double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: cgal_mcf MESH SKELETON.obj\n";
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh;
  // The PMP reader goes through a polygon soup (duplicate points merged,
  // orientation repaired), so a file that rbfskel welds on reading is not
  // refused here for the same duplicates.
  if (!CGAL::Polygon_mesh_processing::IO::read_polygon_mesh(argv[1], mesh) || mesh.is_empty()) {
    std::cerr << "cgal_mcf: cannot read a polygon mesh from " << argv[1] << "\n";
    return 1;
  }
  if (!CGAL::is_triangle_mesh(mesh)) {
    CGAL::Polygon_mesh_processing::triangulate_faces(mesh);
  }
  const double read_s = since(start);

  const auto t = std::chrono::steady_clock::now();
  Skeleton skeleton;
  try {
    Skeletonization mcs(mesh);
    mcs(skeleton);  // contract_until_convergence, then convert_to_skeleton
  } catch (const std::exception& e) {
    std::cerr << "cgal_mcf: skeletonization failed: " << e.what() << "\n";
    return 1;
  }
  const double skeleton_s = since(t);

  const auto w = std::chrono::steady_clock::now();
  std::ofstream out(argv[2]);
  out.precision(17);
  out << "# CGAL " << CGAL_VERSION_STR << " mean curvature flow skeleton: "
      << boost::num_vertices(skeleton) << " nodes (v), " << boost::num_edges(skeleton)
      << " edges (l, 1-based)\n";
  // Boost's vecS vertex descriptors are 0..n-1 in order, so they are the
  // OBJ indices less one.
  for (auto v : CGAL::make_range(boost::vertices(skeleton))) {
    const Point& p = skeleton[v].point;
    out << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  for (auto e : CGAL::make_range(boost::edges(skeleton))) {
    out << "l " << boost::source(e, skeleton) + 1 << ' ' << boost::target(e, skeleton) + 1 << '\n';
  }
  out.close();
  if (!out) {
    std::cerr << "cgal_mcf: cannot write " << argv[2] << "\n";
    return 1;
  }
  const double write_s = since(w);

  std::printf("cgal_mcf version=%s vertices=%zu nodes=%zu edges=%zu read_s=%.4f skeleton_s=%.4f write_s=%.4f wall_s=%.4f\n",
              CGAL_VERSION_STR, static_cast<size_t>(mesh.number_of_vertices()), static_cast<size_t>(boost::num_vertices(skeleton)),
              static_cast<size_t>(boost::num_edges(skeleton)), read_s, skeleton_s, write_s, since(start));
  return 0;
}
