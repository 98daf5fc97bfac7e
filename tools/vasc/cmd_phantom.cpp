// vasc phantom KIND OUT: synthetic vessel images with known geometry.
#include "command.h"

#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>

namespace {

struct Phantom_options {
  std::string kind, output, labels_output, type = "float32", spacing = "0.5,0.5,0.5", dims;
  double margin = 3.0;
  bool labels = false;
  cgal_vasc::phantom::Phantom_parameters shape;
  cgal_vasc::phantom::Raster_parameters raster;
};

template <class T>
cgal_vasc::image::Image<T> quantise(const cgal_vasc::image::Image_f& f) {
  cgal_vasc::image::Image<T> out(f.geometry());
  const double lo = double(std::numeric_limits<T>::min()), hi = double(std::numeric_limits<T>::max());
  for (std::size_t v = 0; v < f.size(); ++v)
    out[v] = T(std::clamp(std::round(double(f[v])), lo, hi));
  return out;
}

void run(const Phantom_options& o) {
  using namespace cgal_vasc;
  auto ph = phantom::make_phantom(o.kind, o.shape);
  const auto spacing = vasc::parse_triplet(o.spacing, "--spacing");
  image::Image_geometry g;
  if (o.dims.empty())
    g = phantom::grid_around(*ph, spacing, o.margin);
  else {
    const auto d = vasc::parse_triplet(o.dims, "--dims");
    for (double x : d)
      if (!(x >= 1 && x <= 1e5) || x != std::floor(x))
        throw Invalid_input("--dims: expected three positive integers, got '" + o.dims + "'");
    g = phantom::grid_centred(*ph, spacing, {std::size_t(d[0]), std::size_t(d[1]), std::size_t(d[2])});
  }
  if (o.labels) {
    io::write_image(o.output, phantom::rasterize_labels(*ph, g));
  } else {
    const auto gray = phantom::rasterize_gray(*ph, g, o.raster);
    if (o.type == "float32")
      io::write_image(o.output, gray);
    else if (o.type == "uint8")
      io::write_image(o.output, quantise<std::uint8_t>(gray));
    else if (o.type == "int16")
      io::write_image(o.output, quantise<std::int16_t>(gray));
    else
      throw Invalid_input("--type must be float32, uint8 or int16, not '" + o.type + "'");
  }
  if (!o.labels_output.empty())
    io::write_image(o.labels_output, phantom::rasterize_labels(*ph, g));
  std::ostringstream msg;
  msg << ph->name() << ": " << g.nx() << "x" << g.ny() << "x" << g.nz() << " voxels, volume " << ph->volume()
      << " mm^3, " << ph->branches().size() << " branch(es) -> " << o.output;
  vasc::logger().info(msg.str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Phantom_options>();
  app.add_option("KIND", o->kind, "sphere, tube, curved_tube, y_bifurcation (carotid), parallel_tubes")->required();
  app.add_option("OUT", o->output, "output image (.nii, .nii.gz, .mha, ...)")->required();
  app.add_option("--spacing", o->spacing, "voxel spacing x,y,z (mm; anisotropy allowed)");
  app.add_option("--margin", o->margin, "background around the phantom's bounds (mm)");
  app.add_option("--dims", o->dims, "grid size NX,NY,NZ centred on the phantom instead of --margin (voxels)");
  app.add_option("--radius", o->shape.radius, "sphere / tube radius; common carotid radius for y_bifurcation (mm)");
  app.add_option("--length", o->shape.length, "straight / parallel tube length (mm)");
  app.add_option("--major-radius", o->shape.major_radius, "curved tube centre-line radius (mm)");
  app.add_option("--angle", o->shape.angle, "curved tube arc (degrees)");
  app.add_option("--gap", o->shape.gap, "wall-to-wall gap of the parallel tubes (mm)");
  app.add_option("--stenosis", o->shape.stenosis,
                 "fractional diameter reduction (0..1, NASCET) of the ICA (y_bifurcation) or the tube's middle");
  app.add_option("--background", o->raster.background, "gray value outside the vessel (image units)");
  app.add_option("--vessel", o->raster.vessel, "gray value inside the vessel (image units)");
  app.add_option("--supersampling", o->raster.supersampling, "partial-volume sub-samples per axis (1..16)");
  app.add_option("--blur", o->raster.blur_sigma, "Gaussian point spread function sigma (mm)");
  app.add_option("--bias", o->raster.bias_amplitude, "relative amplitude of the smooth multiplicative bias field (0..1)");
  app.add_option("--bias-period", o->raster.bias_period, "period of the bias field (mm)");
  app.add_option("--noise", o->raster.noise_sigma, "standard deviation of additive Gaussian noise (image units)");
  app.add_option("--seed", o->raster.seed, "random seed of the noise and bias (same seed, same file)");
  app.add_option("--type", o->type, "voxel type of the gray image: float32, uint8 or int16 (rounded, clamped)");
  app.add_flag("--labels", o->labels, "write the binary label image (voxel centre inside) instead of the gray image");
  app.add_option("--labels-out", o->labels_output, "also write the binary label image to this file");
  app.callback([o]() { run(*o); });
}

} // namespace

VASC_COMMAND("phantom", 5, "Write a synthetic vessel image with known geometry (sphere, tubes, carotid bifurcation)", setup);
