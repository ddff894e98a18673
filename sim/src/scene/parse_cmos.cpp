// Scene section read by the CMOS camera model (docs/camera.md, "Scene keys").
//
//   cmos:
//     preset: green-cast          # applied first ...
//     noise: {read_noise_e: 6}    # ... then any stage parameter overrides it
//     schedule:
//       - {t: 12, ramp_s: 2, white_balance_gains: [1.0, 1.0, 1.0]}
#include "lfsim/sim/camera/cmos.hpp"
#include "scene/sections.hpp"

namespace lfsim::sim::scene_parse {
namespace {

using yaml::Range;

void parse_exposure(const yaml::Reader& r, ExposureStage& s) {
  s.enabled = r.get_bool("enabled", s.enabled);
  s.time_scale = r.get("time_scale", s.time_scale, Range::closed(1e-3, 100.0));
  s.gain = r.get("gain", s.gain, Range::closed(0.1, 64.0));
  s.illumination_scale = r.get("illumination_scale", s.illumination_scale, Range::closed(0.0, 1000.0));
  r.finish();
}

void parse_auto_exposure(const yaml::Reader& r, AutoExposureStage& s) {
  s.enabled = r.get_bool("enabled", s.enabled);
  s.target = r.get("target", s.target, Range::closed(1e-3, 1.0));
  s.time_constant_s = r.get("time_constant_s", s.time_constant_s, Range::closed(0.0, 60.0));
  s.min_time_scale = r.get("min_time_scale", s.min_time_scale, Range::closed(1e-3, 100.0));
  s.max_time_scale = r.get("max_time_scale", s.max_time_scale, Range::closed(s.min_time_scale, 100.0));
  s.max_gain = r.get("max_gain", s.max_gain, Range::closed(1.0, 64.0));
  s.settle_first_frame = r.get_bool("settle_first_frame", s.settle_first_frame);
  r.finish();
}

void parse_vignetting(const yaml::Reader& r, VignettingStage& s) {
  s.enabled = r.get_bool("enabled", s.enabled);
  s.model = r.get_enum("model", s.model, {"cos4", "poly"});
  s.focal_px = r.get("focal_px", s.focal_px, Range::closed(0.0, 1e6));
  s.poly = r.get_array<3>("poly", s.poly, Range::closed(-10.0, 10.0));
  r.finish();
}

}  // namespace

void parse_cmos(const yaml::Reader& r, CmosConfig& out) {
  // The preset replaces the whole configuration, so it is read before any override.
  if (r.has("preset")) {
    const std::string name = r.get_enum("preset", out.preset, cmos_preset_names());
    out = cmos_preset(name);
  } else {
    r.get_string("preset", out.preset);
  }
  parse_exposure(r.child("exposure"), out.exposure);
  parse_auto_exposure(r.child("auto_exposure"), out.auto_exposure);
  parse_vignetting(r.child("vignetting"), out.vignetting);
  {
    const yaml::Reader s = r.child("motion_blur");
    out.motion_blur.enabled = s.get_bool("enabled", out.motion_blur.enabled);
    out.motion_blur.scale = s.get("scale", out.motion_blur.scale, Range::closed(0.0, 100.0));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("colour_response");
    out.colour_response.enabled = s.get_bool("enabled", out.colour_response.enabled);
    out.colour_response.matrix = s.get_array<9>("matrix", out.colour_response.matrix, Range::closed(-10.0, 10.0));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("bayer");
    out.bayer.enabled = s.get_bool("enabled", out.bayer.enabled);
    s.finish();
  }
  {
    const yaml::Reader s = r.child("noise");
    out.noise.enabled = s.get_bool("enabled", out.noise.enabled);
    out.noise.full_well_e = s.get("full_well_e", out.noise.full_well_e, Range::closed(1.0, 1e7));
    out.noise.read_noise_e = s.get("read_noise_e", out.noise.read_noise_e, Range::closed(0.0, 1e4));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("saturation");
    out.saturation.enabled = s.get_bool("enabled", out.saturation.enabled);
    s.finish();
  }
  {
    const yaml::Reader s = r.child("adc");
    out.adc.enabled = s.get_bool("enabled", out.adc.enabled);
    out.adc.bits = s.get_int("bits", out.adc.bits, Range::closed(4, 16));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("white_balance");
    out.white_balance.enabled = s.get_bool("enabled", out.white_balance.enabled);
    out.white_balance.mode = s.get_enum("mode", out.white_balance.mode, {"gray-world", "fixed"});
    out.white_balance.gains = s.get_array<3>("gains", out.white_balance.gains, Range::closed(1e-3, 100.0));
    out.white_balance.max_gain = s.get("max_gain", out.white_balance.max_gain, Range::closed(1.0, 100.0));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("ccm");
    out.ccm.enabled = s.get_bool("enabled", out.ccm.enabled);
    out.ccm.matrix = s.get_array<9>("matrix", out.ccm.matrix, Range::closed(-10.0, 10.0));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("tone");
    out.tone.enabled = s.get_bool("enabled", out.tone.enabled);
    out.tone.curve = s.get_enum("curve", out.tone.curve, {"srgb", "gamma"});
    out.tone.gamma = s.get("gamma", out.tone.gamma, Range::closed(0.1, 10.0));
    s.finish();
  }
  {
    const yaml::Reader s = r.child("jpeg");
    out.jpeg.enabled = s.get_bool("enabled", out.jpeg.enabled);
    out.jpeg.quality = s.get_int("quality", out.jpeg.quality, Range::closed(1, 100));
    s.finish();
  }
  if (r.has("schedule")) {
    out.schedule.clear();
    double previous_t = 0.0;
    for (const yaml::Reader& er : r.list("schedule")) {
      CmosEvent e;
      if (!er.has("t")) er.fail("t", "missing (the time of the change, s)");
      e.t = er.get("t", e.t, Range::non_negative());
      if (e.t < previous_t) er.fail("t", "events must be in increasing time (previous t = " +
                                             std::to_string(previous_t) + ")");
      previous_t = e.t;
      e.ramp_s = er.get("ramp_s", e.ramp_s, Range::non_negative());
      if (er.has("white_balance_gains")) {
        e.set_white_balance_gains = true;
        e.white_balance_gains = er.get_array<3>("white_balance_gains", e.white_balance_gains, Range::closed(1e-3, 100.0));
      } else {
        er.get_array<3>("white_balance_gains", e.white_balance_gains);
      }
      if (er.has("colour_matrix")) {
        e.set_colour_matrix = true;
        e.colour_matrix = er.get_array<9>("colour_matrix", e.colour_matrix, Range::closed(-10.0, 10.0));
      } else {
        er.get_array<9>("colour_matrix", e.colour_matrix);
      }
      if (er.has("illumination_scale")) {
        e.set_illumination_scale = true;
        e.illumination_scale = er.get("illumination_scale", e.illumination_scale, Range::closed(0.0, 1000.0));
      } else {
        er.get("illumination_scale", e.illumination_scale);
      }
      er.finish();  // an unknown key (a misspelt change) is the better message
      if (!e.set_white_balance_gains && !e.set_colour_matrix && !e.set_illumination_scale)
        er.fail("t", "the event changes nothing (set white_balance_gains, colour_matrix or illumination_scale)");
      out.schedule.push_back(e);
    }
  } else {
    r.list("schedule");
  }
  r.finish();
}

}  // namespace lfsim::sim::scene_parse
