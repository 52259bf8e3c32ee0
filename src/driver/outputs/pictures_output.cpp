// The pictures: frames/frame_NNNN.png beside each .vtp, through one fixed
// camera for the whole run, and montage.png of them at the end.
#include "output_channel.hpp"

#include "electrodem/render/frame_render.hpp"

#include <algorithm>

namespace electrodem::driver {
namespace {

namespace fs = std::filesystem;

/// The particles with a marker at each feed's nozzle at 65 times from the start to the end
/// (radius: the largest member's), so that the camera frames the print ([[feed]]).
ParticleStore withNozzles(const ParticleStore& s, const std::vector<Feed>& feeds, double duration,
                          const SpeciesTable& species) {
  ParticleStore view = s;
  for (const Feed& f : feeds) {
    double r = 0.0;
    for (const FeedMember& m : f.params().members) r = std::max(r, m.radius);
    // Along the whole path (a raster's corners too, not only its start, middle and end).
    constexpr int kSamples = 64;
    for (int k = 0; k <= kSamples; ++k) {
      ParticleSpec p;
      p.position = f.nozzlePosition(duration * k / kSamples);
      p.radius = r;
      p.species = f.params().members.front().species;
      view.add(p, species);
    }
  }
  return view;
}

render::FieldOverlay overlayOf(const char* symbol, const char* unit, const Vec3& value,
                               const FieldRegion& region, bool fromMap) {
  render::FieldOverlay f{.symbol = symbol,
                         .unit = unit,
                         .value = value,
                         .fromMap = fromMap,
                         .normal = region.normal,
                         .offset = region.offset,
                         .lo = region.lo,
                         .hi = region.hi};
  using Kind = FieldRegion::Kind;
  f.where = region.kind == Kind::HalfSpace ? render::FieldOverlay::Where::HalfSpace
            : region.kind == Kind::Box     ? render::FieldOverlay::Where::Box
                                           : render::FieldOverlay::Where::Everywhere;
  return f;
}

/// What the frames show besides the particles: the species of the particles and the feeds by
/// name (a wall's species is left out) and the applied E and B (docs/model.md §5) with their
/// regions; a field that is zero everywhere is left out.
render::FrameDecor frameDecorOf(const LorentzLaw& l, const std::vector<std::string>& species,
                                const ParticleStore& s, const std::vector<Feed>& feeds) {
  render::FrameDecor d;
  std::vector<bool> shown(species.size(), false);
  const auto show = [&](std::uint32_t k) {
    if (k < shown.size()) shown[k] = true;
  };
  for (std::size_t i = 0; i < s.size(); ++i) show(s.species(i));
  for (const Feed& f : feeds)
    for (const FeedMember& m : f.params().members) show(m.species);
  for (std::size_t k = 0; k < species.size(); ++k)
    d.speciesNames.push_back(shown[k] ? species[k] : std::string());
  if (!(l.electric == Vec3{}) || l.electricMap)
    d.fields.push_back(
        overlayOf("E", "N/C", l.electric, l.electricRegion, static_cast<bool>(l.electricMap)));
  if (!(l.magnetic == Vec3{}) || l.magneticMap)
    d.fields.push_back(
        overlayOf("B", "T", l.magnetic, l.magneticRegion, static_cast<bool>(l.magneticMap)));
  return d;
}

class PicturesOutput final : public OutputChannel {
public:
  // Fitted to the initial state (and the nozzles' path), also when resuming.
  explicit PicturesOutput(RunView& run)
      : run_(run),
        camera_(render::fitCamera(run.feeds.empty()
                                      ? run.sys.particles()
                                      : withNozzles(run.sys.particles(), run.feeds, run.duration,
                                                    run.sys.forceField().species()),
                                  run.sys.forceField().model().walls)),
        decor_(frameDecorOf(run.sys.forceField().model().lorentz, run.species, run.sys.particles(),
                            run.feeds)) {}
  void resume(const ResumeView& r) override {
    for (const auto& [t, file] : r.ck.run.frames) {
      pictures_.push_back((run_.out / file).replace_extension(".png"));
      times_.push_back(t);
    }
  }
  void frame(FrameView& f) override {
    const fs::path png = fs::path(f.vtp).replace_extension(".png");
    std::vector<Vec3> nozzles;
    for (const Feed& feed : run_.feeds) nozzles.push_back(feed.nozzlePosition(run_.sys.time()));
    render::writeFramePng(run_.sys.particles(), run_.sys.forceField().model().walls, camera_,
                          run_.sys.time(), run_.name, png, nozzles, decor_);
    pictures_.push_back(png);
    times_.push_back(run_.sys.time());
  }
  void finish(EndView&) override {
    if (!pictures_.empty())
      render::writeMontage(pictures_, times_, run_.out / "montage.png", 4, 0.5);
  }

private:
  RunView& run_;
  render::Camera camera_;
  render::FrameDecor decor_;
  std::vector<fs::path> pictures_;
  std::vector<double> times_;
};

} // namespace

std::unique_ptr<OutputChannel> makePicturesOutput(RunView& run) {
  return std::make_unique<PicturesOutput>(run);
}

} // namespace electrodem::driver
