// Real-data tests of the segmentation (VMTK aorta MRA, aortic-dissection CTA), the bundled phantom,
// and the vasc phantom / segment / bench image tools.
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>
#include <cgal_vasc/surface/surface_distance.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/topology.h>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace cgal_vasc;
using namespace cgal_vasc::segment;
using image::Image_f;
using image::Label_image;

namespace {
std::string world_text(const image::Image_geometry& g, const image::Index3& p) {
  const auto w = g.index_to_world(p);
  std::ostringstream o;
  o.precision(10);
  o << w[0] << "," << w[1] << "," << w[2];
  return o.str();
}

// The VMTK aorta: the level set covers only the voxel box i 56-94, j 84-178, k 9-23 (file order).
struct Aorta {
  image::Any_image input;
  Label_image truth; // level set < 0 in the box
  Crop_parameters box;
  Aorta() {
    input = io::read_image(test::shared_data("vmtk-aorta-mra/aorta.mha"));
    const Image_f ls = image::to_float(io::read_image(test::shared_data("vmtk-aorta-mra/aorta-final-levelset.mha")));
    box.box.low = {56, 84, 9};
    box.box.high = {94, 178, 23};
    const Image_f lc = crop(ls, box);
    truth = Label_image(lc.geometry(), 0);
    for (std::size_t v = 0; v < lc.size(); ++v)
      truth[v] = lc[v] < 0 ? 1 : 0;
  }
};
} // namespace

TEST_CASE("real data, VMTK aorta MRA: region growing from one recorded seed reaches Dice >= 0.90", "[segment][real-data]") {
  const Aorta a;
  // The seed, chosen once by hand: file voxel (76, 119, 15), i.e. (20, 35, 6) in the crop, a
  // low-intensity voxel inside the aorta as the paper advises (normalised 0.55, so that
  // I_min = 0.9 * 0.55 = 0.495: the region takes the lumen down to about half its contrast).
  const image::Index3 seed_in_file{76, 119, 15};
  Segment_parameters p;
  p.crop = a.box;
  p.operations = {Operation::normalise, Operation::grow, Operation::binarize};
  p.grow.seeds = {Seed{{double(seed_in_file.i - 56), double(seed_in_file.j - 84), double(seed_in_file.k - 9)},
                       Seed::Units::voxels, {}, {}}};
  const auto r = run_segmentation(a.input, p);
  REQUIRE(r.labels.dims() == a.truth.dims());
  const double d = dice(r.labels, a.truth);
  WARN("VMTK aorta, crop + normalise + region growing (alpha 0.9, one seed): Dice " << d);
  CHECK(d >= 0.90);
  CHECK(r.grow->seeds[0].i_min == Approx(0.9 * r.grow->seeds[0].value));

  // the same seed given in world mm (the crop keeps world coordinates)
  Segment_parameters pw = p;
  const auto g = image::to_float(a.input).geometry();
  const auto w = g.index_to_world(seed_in_file);
  pw.grow.seeds = {Seed{w, Seed::Units::mm, {}, {}}};
  CHECK(run_segmentation(a.input, pw).labels.values() == r.labels.values());

  // the paper's full default sequence (normalise, contrast, grow, binarize, statistical filter)
  Segment_parameters pf;
  pf.crop = a.box;
  pf.grow.seeds = p.grow.seeds;
  const double df = dice(run_segmentation(a.input, pf).labels, a.truth);
  WARN("VMTK aorta, the paper's full sequence: Dice " << df);
  CHECK(df >= 0.88);
}

TEST_CASE("real data, VMTK aorta MRA: the automatic mode", "[segment][real-data]") {
  const Aorta a;
  Segment_parameters p;
  p.crop = a.box;
  p.automatic = true;
  const auto r = run_segmentation(a.input, p);
  REQUIRE(r.automatic);
  CHECK(a.truth.at(r.automatic->seed) == 1); // the seed it found is in the aorta
  const double d = dice(r.labels, a.truth);
  WARN("VMTK aorta, automatic seed and range (full sequence): Dice " << d << ", seed (" << r.automatic->seed.i << ", "
                                                                     << r.automatic->seed.j << ", " << r.automatic->seed.k
                                                                     << "), I_min " << r.automatic->i_min);
  CHECK(d >= 0.85);
}

TEST_CASE("real data, aortic dissection CTA: true lumen with crop, cuts, two seeds, opening and filter", "[segment][real-data]") {
  const auto input = io::read_image(test::shared_data("cta-aortic-dissection/ct_cropped.nii.gz"));
  const Label_image lumen =
      image::to_labels(io::read_image(test::shared_data("cta-aortic-dissection/T716_aorta_true_false_lumen.nii.gz")), "T716");
  const auto& g = input.geometry();
  Label_image truth(g, 0);
  for (std::size_t v = 0; v < truth.size(); ++v)
    truth[v] = lumen[v] == 1 ? 1 : 0;
  // Seeds chosen once by hand, file voxels: the ascending aorta at slice 104 and the compressed
  // true lumen of the descending aorta at slice 20, given in world mm (crop-proof).
  const image::Index3 ascending{51, 47, 104}, descending{45, 72, 20};
  REQUIRE(truth.at(ascending) == 1);
  REQUIRE(truth.at(descending) == 1);

  SECTION("plain region growing from the ascending aorta leaks into the heart") {
    Segment_parameters p;
    p.normalize.mode = Normalize_mode::window;
    p.normalize.low = -200; // HU
    p.normalize.high = 800;
    p.operations = {Operation::normalise, Operation::grow, Operation::binarize};
    p.grow.seeds = {Seed{g.index_to_world(ascending), Seed::Units::mm, 0.5, {}}}; // 300 HU
    const double d = dice(run_segmentation(input, p).labels, truth);
    WARN("aortic dissection, plain region growing from one seed: Dice " << d);
    CHECK(d < 0.5);
  }
  SECTION("crop, paint cuts, two seeds with opening by reconstruction, statistical filter") {
    Segment_parameters p;
    p.normalize.mode = Normalize_mode::window;
    p.normalize.low = -200; // HU: 300 HU -> 0.5, 350 HU -> 0.55
    p.normalize.high = 800;
    Crop_parameters c;
    c.box.low = {33, 31, 0}; // the label's bounding box plus 4 voxels
    c.box.high = {81, 115, 155};
    p.crop = c;
    p.paint = read_paint_file(test::source_file("test/segment/dissection_cuts.paint"));
    p.operations = {Operation::normalise, Operation::crop, Operation::paint, Operation::grow, Operation::binarize,
                    Operation::filter};
    p.grow.seeds = {Seed{g.index_to_world(ascending), Seed::Units::mm, 0.5, 2},
                    Seed{g.index_to_world(descending), Seed::Units::mm, 0.55, 1}};
    const auto r = run_segmentation(input, p);
    const Label_image t = crop(truth, c);
    REQUIRE(r.labels.dims() == t.dims());
    const double d = dice(r.labels, t);
    WARN("aortic dissection, crop + cuts + 2 seeds + opening + filter: Dice " << d << " (target 0.80)");
    CHECK(d >= 0.80);
    CHECK(r.painted > 0);
  }
}

namespace {
// A seeded segmentation of a real image, tessellated: one closed valid surface component holding
// the seed, its volume in a band measured once (doc/image.md), and its distance to the
// marching-tetrahedra iso-surface of the gray image at the grow's I_min (image units), component
// enclosing the seed: no reference vessel surface exists for these images in ../shared/data, so the
// iso-surface of the same intensity rule is the comparison (it shows the voxel staircase).
void check_seeded_vessel(const std::string& name, const image::Any_image& input, const Segment_parameters& p,
                         const image::Index3& seed, double iso_value, double volume_low, double volume_high) {
  const auto r = run_segmentation(input, p);
  REQUIRE(r.grow);
  REQUIRE(r.grow->seeds.size() == 1);
  CHECK(r.grow->seeds[0].voxel == seed);
  CHECK(r.labels(seed.i, seed.j, seed.k) == 1);
  std::size_t n = 0;
  for (std::size_t v = 0; v < r.labels.size(); ++v)
    n += r.labels[v];
  const double voxel_volume = double(n) * r.labels.geometry().voxel_volume();
  auto soup = surface::tessellate_direct(r.labels);
  const auto report = surface::check_soup(soup);
  INFO(name << ": " << surface::to_text(report));
  REQUIRE(report.valid());
  CHECK(report.components == 1);
  // the voxel count times the voxel volume, but for the few vertices split at non-manifold points
  // and moved to their circuit centroids (paper 3.3)
  CHECK(report.volume == Approx(voxel_volume).epsilon(1e-3));
  const auto w = r.labels.geometry().index_to_world(seed);
  CHECK(surface::winding_number(soup, {w[0], w[1], w[2]}) > 0.5); // the seed is inside the surface
  CHECK(report.volume >= volume_low);
  CHECK(report.volume <= volume_high);

  const auto gray = image::to_float(input);
  surface::Marching_tetrahedra_parameters mp;
  mp.iso_value = iso_value;
  auto iso = surface::marching_tetrahedra(gray, mp);
  surface::Component_selection sel;
  sel.keep_point = std::array<double, 3>{w[0], w[1], w[2]};
  surface::select_components(iso, sel);
  const auto to_iso = surface::vertex_to_surface_distance(soup, iso);
  const auto from_iso = surface::vertex_to_surface_distance(iso, soup);
  const double h = std::min({r.labels.geometry().spacing[0], r.labels.geometry().spacing[1], r.labels.geometry().spacing[2]});
  WARN(name << ": " << n << " voxels, " << report.volume << " mm^3, " << report.faces << " triangles, genus "
            << report.component_reports.front().genus << "; voxel surface -> iso-surface " << iso_value
            << ": mean " << to_iso.mean << " p95 " << to_iso.p95 << " max " << to_iso.max
            << " mm; iso-surface -> voxel surface: mean " << from_iso.mean << " p95 " << from_iso.p95 << " max "
            << from_iso.max << " mm (smallest spacing " << h << " mm); filter " << r.filter.filled << "/"
            << r.filter.removed << "/" << r.filter.bridged << ", dropped " << r.dropped);
  CHECK(to_iso.mean < h); // the voxel faces lie within a voxel of the iso-surface on average
  CHECK(from_iso.mean < h);
}
} // namespace

TEST_CASE("real data, intracranial PC-MRA (carotid.vtk): one internal carotid tree grown from a seed", "[segment][real-data]") {
  // Seed chosen once by hand: voxel (50, 25, 6), in the petrous segment of the internal carotid at
  // the bottom of the volume (speed 239, a lower-intensity lumen voxel as the paper advises); alpha
  // 0.9 gives I_min = 215: the carotid siphon, the middle and the anterior cerebral arteries of that
  // side. The two carotid trees join through the circle of Willis only below a speed of about 170.
  Segment_parameters p;
  p.operations = {Operation::normalise, Operation::grow, Operation::binarize, Operation::filter};
  p.normalize.mode = Normalize_mode::window;
  p.normalize.low = 0;
  p.normalize.high = 330;
  p.grow.seeds = {Seed{{50, 25, 6}, Seed::Units::voxels, {}, {}}};
  check_seeded_vessel("carotid.vtk", io::read_image(test::shared_data("intracranial-pcmra/carotid.vtk")), p, {50, 25, 6},
                      0.9 * 239.0, 1150.0, 1450.0);
}

TEST_CASE("real data, brain CTA (AVM.nii.gz): the malformation's coiled vessel grown from a seed", "[segment][real-data]") {
  // Seed chosen once by hand: voxel (63, 86, 105), the deepest voxel of the coiled, dilated vessel
  // of the malformation (value 504, its lumen at about 500). I_min = 0.43 of the window [0, 700],
  // i.e. 301: half the lumen's value plus a margin, because the vessel joins the rest of the tree
  // (the sinuses, through partial-volume contacts) only below about 260; the alpha rule (0.9 x 504)
  // would keep only its core.
  Segment_parameters p;
  p.operations = {Operation::normalise, Operation::grow, Operation::binarize, Operation::filter};
  p.normalize.mode = Normalize_mode::window;
  p.normalize.low = 0;
  p.normalize.high = 700;
  p.grow.seeds = {Seed{{63, 86, 105}, Seed::Units::voxels, 0.43, {}}};
  check_seeded_vessel("AVM.nii.gz", io::read_image(test::shared_data("cta-brain-avm/AVM.nii.gz")), p, {63, 86, 105},
                      0.43 * 700.0, 1650.0, 2100.0);
}

TEST_CASE("vasc segment: the carotid tree of carotid.vtk from a seed", "[segment][real-data][tool]") {
  test::Temp_dir dir("segment_carotid");
  const auto out = (dir / "carotid.nii.gz").string();
  const auto r = test::run_vasc("segment \"" + test::shared_data("intracranial-pcmra/carotid.vtk").string() + "\" \"" +
                                out + "\" --ops normalise,grow,binarize,filter --normalise window --window 0,330 --seed 50,25,6");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("keep the seeds' components") != std::string::npos);
  const auto labels = std::get<Label_image>(io::read_image(out).stored);
  CHECK(labels(50, 25, 6) == 1);
}

TEST_CASE("bundled phantom: regenerating it gives the same bytes, and it segments", "[segment][phantom][tool]") {
  const auto bundled = test::source_file("data/phantom_carotid.nii.gz");
  REQUIRE(std::filesystem::exists(bundled));
  test::Temp_dir dir("phantom");
  // the command of doc/image.md
  const auto r = test::run_vasc("phantom y_bifurcation \"" + (dir / "p.nii.gz").string() +
                                "\" --spacing 0.7,0.7,0.8 --dims 64,40,96 --background 50 --vessel 180 --noise 8 "
                                "--blur 0.4 --bias 0.1 --seed 2001 --type uint8 --labels-out \"" +
                                (dir / "truth.nii.gz").string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto a = io::read_image(bundled), b = io::read_image(dir / "p.nii.gz");
  CHECK(image::to_float(a).values() == image::to_float(b).values());
  CHECK(read_file_bytes(bundled) == read_file_bytes(dir / "p.nii.gz"));
  CHECK(std::filesystem::file_size(bundled) < 200 * 1024);
  // the grid holds the whole phantom: the label volume matches the analytic volume
  const Label_image truth = image::to_labels(io::read_image(dir / "truth.nii.gz"), "truth");
  std::size_t n = 0;
  for (std::size_t v = 0; v < truth.size(); ++v)
    n += truth[v];
  const phantom::Y_bifurcation y;
  CHECK(double(n) * truth.geometry().voxel_volume() == Approx(y.volume()).epsilon(0.05));

  // vasc segment on it: the automatic mode, and a seed in world mm (the CCA inlet region)
  const auto s1 = test::run_vasc("segment \"" + bundled.string() + "\" \"" + (dir / "auto.nii.gz").string() + "\" --auto");
  INFO(s1.output);
  REQUIRE(s1.exit_code == 0);
  const double d_auto = dice(image::to_labels(io::read_image(dir / "auto.nii.gz"), "auto"), truth);
  CHECK(d_auto > 0.85);
  const auto s2 = test::run_vasc("segment \"" + bundled.string() + "\" \"" + (dir / "seed.nii.gz").string() +
                                 "\" --seed-world 0,0,-20 --i-min 0.5 --blurred \"" + (dir / "blur.nii.gz").string() +
                                 "\"");
  INFO(s2.output);
  REQUIRE(s2.exit_code == 0);
  const double d_seed = dice(image::to_labels(io::read_image(dir / "seed.nii.gz"), "seed"), truth);
  CHECK(d_seed > 0.88);
  WARN("bundled phantom: Dice automatic " << d_auto << ", seeded " << d_seed);
  const Image_f blurred = image::to_float(io::read_image(dir / "blur.nii.gz"));
  CHECK(blurred.dims() == truth.dims());
}

TEST_CASE("vasc segment and vasc phantom: bad input gives one-line errors", "[segment][tool][bad-input]") {
  test::Temp_dir dir("segbad");
  const auto bundled = test::source_file("data/phantom_carotid.nii.gz").string();
  auto r = test::run_vasc("segment \"" + bundled + "\" \"" + (dir / "o.nii.gz").string() + "\" --seed 500,0,0");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("outside the image") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "o.nii.gz"));
  r = test::run_vasc("segment \"" + bundled + "\" \"" + (dir / "o.nii.gz").string() + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("needs a seed") != std::string::npos);
  r = test::run_vasc("segment \"" + bundled + "\" \"" + (dir / "o.nii.gz").string() + "\" --auto --ops normalise,blob");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("blob") != std::string::npos);
  {
    std::ofstream bad(dir / "bad.paint");
    bad << "sphere 0 mm 0 0 0 3\nbox 0 mm 1 2 3\n";
  }
  r = test::run_vasc("segment \"" + bundled + "\" \"" + (dir / "o.nii.gz").string() + "\" --auto --paint \"" +
                     (dir / "bad.paint").string() + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("line 2") != std::string::npos);
  r = test::run_vasc("segment \"" + bundled + "\" \"" + (dir / "o.nii.gz").string() + "\" --seed 1,2");
  CHECK(r.exit_code != 0);
  r = test::run_vasc("phantom torus \"" + (dir / "t.nii.gz").string() + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("unknown kind") != std::string::npos);
  r = test::run_vasc("phantom sphere \"" + (dir / "t.nii.gz").string() + "\" --radius -2");
  CHECK(r.exit_code != 0);
  CHECK_FALSE(std::filesystem::exists(dir / "t.nii.gz"));
}

TEST_CASE("vasc bench image runs and prints ratios", "[segment][tool]") {
  const auto r = test::run_vasc("bench image --sizes 48x40x32 --repeats 1");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("blur (eq. 4") != std::string::npos);
  CHECK(r.output.find("region growing") != std::string::npos);
  CHECK(r.output.find("ratio") != std::string::npos);
}
