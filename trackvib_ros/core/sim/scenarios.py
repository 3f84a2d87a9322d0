"""Named simulation scenarios from the brief's field cases (section 3 table, section 5 data).

Each scenario is one vehicle pass over a station; ``scenario_config(name, ...)`` returns
its SimConfig, with optional overrides (speed, corrugation depth scale, sample rate, seed).
Inputs the studies do not give (roughness spectra, corrugation depths, some vehicle
masses) are ASSUMED and say so in the description.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from ..errors import ConfigError
from ..track.presets import preset
from .roughness import Corrugation, Polygon, level_spectrum_roughness, us_class_roughness
from .simulate import Sensor, SimConfig
from .vehicle import beijing_metro, high_speed_emu, metro_type_a, nanjing_half_vehicle

# one-third-octave wavelength bands (m) and an ILLUSTRATIVE smooth-rail roughness level
# spectrum (dB re 1 um), falling ~10 dB per decade of wavelength; not a standard's curve
ROUGH_WAVELENGTHS_M = (0.5, 0.4, 0.315, 0.25, 0.2, 0.16, 0.125, 0.1, 0.08, 0.063, 0.05, 0.04,
                       0.0315, 0.025, 0.02, 0.016, 0.0125, 0.01)
ROUGH_LEVELS_DB = (8, 7, 6, 5, 4, 3, 2, 1, 0, -1, -2, -3, -4, -5, -6, -7, -8, -9)


def background_roughness(seed: int):
    return level_spectrum_roughness(ROUGH_WAVELENGTHS_M, ROUGH_LEVELS_DB, seed=seed)


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    speed_kmh: float
    build: object          # (speed_m_s, depth_scale, seed) -> SimConfig without rate override


def _metro_tangent(v, depth_scale, seed):
    return SimConfig(
        track=preset("metro-tangent-dtvi"), vehicle=metro_type_a(), speed_m_s=v,
        sensors=(Sensor(id="rail_mid", offset_m=0.3, full_scale_m_s2=5000.0),
                 Sensor(id="rail_support", offset_m=0.0, full_scale_m_s2=5000.0),
                 Sensor(id="sleeper", kind="sleeper", full_scale_m_s2=500.0)),
        rail_roughness=(background_roughness(seed),
                        Corrugation(wavelength_m=1 / 30, depth_m=20e-6 * depth_scale),
                        Corrugation(wavelength_m=1 / 60, depth_m=10e-6 * depth_scale)),
        noise_asd_m_s2_rthz=0.002, seed=seed)


def _beijing(v, depth_scale, seed):
    return SimConfig(
        track=preset("beijing-ladder"), vehicle=beijing_metro(), speed_m_s=v,
        sensors=(Sensor(id="rail_mid", offset_m=0.3125, full_scale_m_s2=2000.0),
                 Sensor(id="ladder_beam", kind="beam", full_scale_m_s2=500.0)),
        rail_roughness=(background_roughness(seed),
                        Corrugation(wavelength_m=0.08, depth_m=0.1e-3 * depth_scale)),
        f_max_hz=3000.0, approach_m=4.0, departure_m=4.0, noise_asd_m_s2_rthz=0.002,
        seed=seed)


def _nanjing(v, depth_scale, seed):
    return SimConfig(
        track=preset("nanjing-elastic-block"), vehicle=nanjing_half_vehicle(), speed_m_s=v,
        sensors=(Sensor(id="rail_mid", offset_m=0.2725, full_scale_m_s2=2000.0),
                 Sensor(id="block", kind="sleeper", full_scale_m_s2=500.0)),
        rail_roughness=(us_class_roughness(6, (1.0, 30.0), seed=seed),
                        background_roughness(seed + 1)),
        noise_asd_m_s2_rthz=0.002, seed=seed)


def _curve_polygon(v, depth_scale, seed):
    return SimConfig(
        track=preset("metro-curve-dtvi"), vehicle=metro_type_a(), speed_m_s=v,
        sensors=(Sensor(id="rail_mid", offset_m=0.3125, full_scale_m_s2=2000.0),
                 Sensor(id="sleeper", kind="sleeper", full_scale_m_s2=500.0)),
        rail_roughness=(background_roughness(seed),),
        wheel_roughness=(Polygon(order=6, amplitude_m=0.1e-3 * depth_scale, wheels=(0,)),),
        noise_asd_m_s2_rthz=0.002, seed=seed)


def _crts(damper: bool):
    def build(v, depth_scale, seed):
        return SimConfig(
            track=preset("crts2-slab-damper-1000" if damper else "crts2-slab"),
            vehicle=high_speed_emu(), speed_m_s=v,
            sensors=(Sensor(id="rail_mid", offset_m=0.325, full_scale_m_s2=10000.0),
                     Sensor(id="rail_support", offset_m=0.0, full_scale_m_s2=10000.0)),
            rail_roughness=(background_roughness(seed),),
            approach_m=8.0, departure_m=8.0, noise_asd_m_s2_rthz=0.002, seed=seed)
    return build


SCENARIOS = {s.name: s for s in [
    Scenario("metro-tangent-roaring",
             "Metro tangent track with common (DTVI) fasteners, type A car at 60 km/h over "
             "roaring-rail corrugation: 33.3 mm (500 Hz) 20 um and 16.7 mm (1000 Hz) 10 um "
             "peak to peak (depths ASSUMED), on an illustrative background roughness. Rail "
             "mid-span, rail over the support, sleeper.", 60.0, _metro_tangent),
    Scenario("beijing-ladder-corrugation",
             "Beijing ladder track (ladder sleepers on polyurethane bearings), the study's "
             "train at 40 km/h over 80 mm corrugation of 0.1 mm depth (ASSUMED; the study "
             "saw 6-8 cm), on background roughness. Rail mid-span and ladder beam.", 40.0,
             _beijing),
    Scenario("nanjing-elastic-block",
             "Nanjing elastic-block track in a soft-soil tunnel, the study's half vehicle at "
             "80 km/h over US class 6 random irregularity (1-30 m) plus short-wave background "
             "roughness. Rail mid-span and block.", 80.0, _nanjing),
    Scenario("metro-curve-polygon",
             "Metro curve (R = 350 m; vertical dynamics only, no curving or friction) with "
             "DTVI fasteners, type A car at 50 km/h whose leading wheel is a 6th-order polygon "
             "of 0.1 mm radius amplitude (passing frequency n v / (pi D) = 31.6 Hz).", 50.0,
             _curve_polygon),
    Scenario("crts2-slab-300",
             "CRTS II slab track (rail on pads on a rigid slab), high-speed EMU (ASSUMED "
             "data) at 300 km/h on background roughness. Rail mid-span and over the support.",
             300.0, _crts(False)),
    Scenario("crts2-slab-300-damper",
             "As crts2-slab-300 with rail dampers tuned to 1000 Hz (15 kg, loss factor 0.35) "
             "at mid-span of every bay.", 300.0, _crts(True)),
]}


def scenario_config(name: str, speed_kmh: float | None = None, depth_scale: float = 1.0,
                    sample_rate_hz: float | None = None, seed: int = 0) -> SimConfig:
    try:
        sc = SCENARIOS[name]
    except KeyError:
        raise ConfigError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
    if not 0 <= depth_scale <= 20:
        raise ConfigError(f"depth scale must be 0-20, got {depth_scale}")
    cfg = sc.build((speed_kmh or sc.speed_kmh) / 3.6, depth_scale, seed)
    return replace(cfg, sample_rate_hz=sample_rate_hz) if sample_rate_hz else cfg
