"""The cohesive zone (paper eqs. 12-19) at the level of the contact kernel: one slave node on a
rigid plane driven along prescribed separation paths.  The work is integrated here, independently
of the kernel's own energy terms, as the force on the node times its displacement."""
import numpy as np
import pytest

from impact.cohesive import (AdhesionError, AdhesionModel, C_BOND, C_CLAMP, C_D, C_GC, C_LATCH, C_PHI,
                             C_REG, C_STORED, C_WORK, N_CZ_STATE, Region, table3)
from impact.contact import cohesive_contact_kernel

A = 1e-12        # node area, m^2
GC = 9.3         # J/m^2
DF = 0.54e-6     # m
TAU = 2 * GC / DF


def constant(gc=GC, df=DF, **kw):
    """A law with constant G_c (c2 = c3 = 0) in region I."""
    kw.setdefault("region_rule", "I")
    return AdhesionModel(regions={"I": Region(gc, 0.0, 0.0, df), "III": Region(50.0, 0.0, 0.0, 2.86e-6)}, **kw)


class Node:
    """One slave node on the rigid plane z = 0; ``move(r, z)`` sets its position (m)."""

    def __init__(self, model, T=300.0, dt=1e-10, velocity=0.0, mu=0.3):
        self.p = model.kernel_params(velocity)
        self.cz = np.zeros((1, N_CZ_STATE))
        self.arr = [np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), -np.ones(1, np.int64), np.zeros(1)]
        self.x = np.array([[1e-6, 0.0]])
        self.T, self.dt, self.mu, self.t = T, dt, mu, 0.0
        self.f = np.zeros(2)
        self.work = 0.0
        self.heat = 0.0
        self.friction = 0.0

    def move(self, r, z, T=None):
        xp = self.x.copy()
        self.x = np.array([[1e-6 + r, z]])
        f = np.zeros_like(self.x)
        heat = np.zeros(1)
        ut, gap, fn, ft, seg, tpar = self.arr
        d, n, lim, ncl = cohesive_contact_kernel(
            self.x, xp, np.array([1e-12]), np.array([0]), np.zeros(0, np.int64), True, 0.0, 0.5, 1e-9,
            self.mu, ut, gap, fn, ft, seg, tpar, f, heat, 0.5, 1e30, self.cz, self.p,
            np.array([self.T if T is None else T]), np.array([A]), self.dt, self.t)
        # work done ON the interface by whoever moves the node: -F_on_node . dx (trapezoid)
        self.work += -0.5 * (self.f + f[0]) @ (self.x[0] - xp[0])
        self.f = f[0].copy()
        self.heat += heat[0]
        self.friction += d
        self.t += self.dt
        return f[0]

    def bond(self):
        """First contact: a slight penetration bonds the node (immediate bonding)."""
        self.move(0.0, -1e-13)
        self.move(0.0, 0.0)
        assert self.cz[0, C_BOND] == 1.0

    def state(self, col):
        return self.cz[0, col]


def _path(node, rs, zs):
    out = []
    for r, z in zip(rs, zs):
        out.append(node.move(r, z))
    return np.array(out)


@pytest.mark.parametrize("mode, dr, dz", [("I", 0.0, 1.0), ("II", 1.0, 0.0), ("mixed", 0.6, 0.8)])
def test_full_separation_dissipates_gc_times_area(mode, dr, dz):
    """Pure mode I, pure mode II and mixed mode: the work to separate completely is G_c A, the peak
    traction is tau_max = 2 G_c/delta_f (34.4 MPa for the paper's 9.3 J/m^2, 0.54 µm)."""
    node = Node(constant())
    node.bond()
    s = np.linspace(0.0, 1.2 * DF, 3000)[1:]
    f = _path(node, dr * s, dz * s)
    assert node.state(C_BOND) == 2.0 and node.state(C_D) == 1.0       # debonded for good
    assert node.work == pytest.approx(GC * A, rel=1e-3)                 # measured 1e-7
    assert node.state(C_PHI) == pytest.approx(GC * A, rel=1e-9)        # the law's fracture energy
    traction = np.hypot(f[:, 0], f[:, 1]) / A
    assert traction.max() == pytest.approx(TAU, rel=2e-3)               # measured 5e-4 (step 2e-10 m)
    assert TAU == pytest.approx(34.44e6, rel=1e-3)
    assert node.friction == 0.0 and node.heat == 0.0                    # bonded: no sliding


def test_unloading_follows_the_damaged_secant_and_reloads_on_it():
    node = Node(constant())
    node.bond()
    dc = 0.5 * DF
    dmax = dc + 0.4 * (DF - dc)
    _path(node, np.zeros(400), np.linspace(0, dmax, 401)[1:])
    D = node.state(C_D)
    assert D == pytest.approx(DF * (dmax - dc) / (dmax * (DF - dc)), rel=1e-12)   # eq. 15
    K = TAU / dc
    # unload to zero separation: traction = (1 - D) K delta all the way (no further damage)
    zs = np.linspace(dmax, 0.0, 201)[1:]
    f = _path(node, np.zeros_like(zs), zs)
    assert np.allclose(-f[:-1, 1] / A, (1 - D) * K * zs[:-1], rtol=1e-9)
    assert node.state(C_D) == D
    # reload on the same secant up to dmax, then softening continues
    zs = np.linspace(0.0, dmax, 201)[1:]
    f = _path(node, np.zeros_like(zs), zs)
    assert np.allclose(-f[:, 1] / A, (1 - D) * K * zs, rtol=1e-9) and node.state(C_D) == D
    node.move(0.0, dmax + 0.05 * (DF - dc))
    assert node.state(C_D) > D
    # the law's fracture energy at delta_max equals the loading area minus the secant's
    d2 = node.state(C_D)
    dm2 = dmax + 0.05 * (DF - dc)
    assert node.state(C_PHI) == pytest.approx(0.5 * K * dc * dm2 * d2 * A, rel=1e-9)


def test_compression_never_damages():
    """Pressed into the plane (delta_n < 0), no shear: hard contact, no damage, no cohesive energy."""
    node = Node(constant())
    node.bond()
    zs = -np.linspace(0.0, 5e-9, 200)
    f = _path(node, np.zeros_like(zs), zs)
    assert node.state(C_D) == 0.0 and node.state(C_PHI) == 0.0 and node.state(C_STORED) == 0.0
    kn = 0.5 * 1e-12 / 1e-9 ** 2
    assert f[-1, 1] == pytest.approx(kn * 5e-9)        # the penalty (hard contact) pressure
    assert node.state(C_BOND) == 1.0


def test_shear_in_compression_damages_by_shear_only():
    node = Node(constant())
    node.bond()
    s = np.linspace(0.0, 1.2 * DF, 2000)[1:]
    _path(node, s, -1e-9 * np.ones_like(s))
    assert node.state(C_BOND) == 2.0 and node.state(C_PHI) == pytest.approx(GC * A, rel=1e-9)
    # after the bond failed the node slides with friction; the normal penalty does no work (no
    # normal motion) and the stick spring holds (mu f_n)^2 / (2 k_n)
    kn = 0.5 * 1e-12 / 1e-9 ** 2
    stick = 0.5 * (0.3 * kn * 1e-9) ** 2 / kn
    assert node.friction > 0
    assert node.work - node.friction - stick == pytest.approx(GC * A, rel=1e-3)


@pytest.mark.parametrize("T, rate", [(298.0, 1.9), (304.0, 2.2), (298.0, 20.0), (330.0, 2.0)])
def test_rate_and_temperature_dependence_region_I(T, rate):
    """Opened at a constant separation rate and temperature: the dissipated energy is eq. 19 with
    the region-I row of Table 3 (the latch takes the rate at which the node starts to open)."""
    model = table3()
    model = AdhesionModel(regions=model.regions, region_rule="I")
    node = Node(model, T=T, dt=1e-10)
    node.bond()
    step = rate * node.dt
    n = int(1.1 * DF / step) + 2
    s = step * np.arange(1, n + 1)
    _path(node, np.zeros_like(s), s)
    expect = -81.0 + 0.292 * T + 0.702 * rate
    assert node.state(C_GC) == pytest.approx(expect, rel=1e-9)
    assert node.work == pytest.approx(expect * A, rel=5e-3)
    assert node.state(C_PHI) == pytest.approx(expect * A, rel=1e-9)


@pytest.mark.parametrize("T, rate", [(360.0, 60.0), (380.0, 70.0)])
def test_rate_and_temperature_dependence_region_III(T, rate):
    model = AdhesionModel(regions=table3().regions, region_rule="III")
    node = Node(model, T=T, dt=1e-11)
    node.bond()
    step = rate * node.dt
    df = 2.86e-6
    n = int(1.1 * df / step) + 2
    s = step * np.arange(1, n + 1)
    _path(node, np.zeros_like(s), s)
    expect = -251.7 - 1.23 * T + 13.22 * rate
    assert node.state(C_REG) == 1.0
    assert node.work == pytest.approx(expect * A, rel=5e-3)
    assert node.state(C_PHI) == pytest.approx(expect * A, rel=1e-9)


@pytest.mark.parametrize("outside, expect", [("extrapolate", -81.0 + 0.292 * 320.0 + 0.702 * 20.0),
                                             ("clamp", -81.0 + 0.292 * 304.0 + 0.702 * 2.2)])
def test_outside_the_calibrated_range(outside, expect):
    """Table 3's region I was calibrated on T_s 298-304 K and 1.9-2.2 m/s: opened at 320 K and
    20 m/s, eq. 19 is extrapolated (default) or evaluated at the range's edge (clamp)."""
    from dataclasses import replace
    model = replace(table3(), region_rule="I", outside_range=outside)
    node = Node(model, T=320.0, dt=1e-10)
    node.bond()
    step = 20.0 * node.dt
    s = step * np.arange(1, int(1.1 * DF / step) + 2)
    _path(node, np.zeros_like(s), s)
    assert node.state(C_GC) == pytest.approx(expect, rel=1e-9)
    assert node.state(C_PHI) == pytest.approx(expect * A, rel=1e-9)


def test_gc_latched_once_the_node_opens():
    """A temperature rise after the node started to open does not change its G_c."""
    model = AdhesionModel(regions=table3().regions, region_rule="I")
    node = Node(model, T=300.0)
    node.bond()
    for z in np.linspace(0, 0.1 * DF, 50)[1:]:
        node.move(0.0, z)
    assert node.state(C_LATCH) == 1.0
    g = node.state(C_GC)
    node.move(0.0, 0.11 * DF, T=400.0)
    assert node.state(C_GC) == g


def test_region_rule_by_temperature_and_clamping():
    m = table3()
    assert m.region_rule == "temperature" and m.region_switch == 330.0
    assert m.region_at(329.9, 5.0) == "I" and m.region_at(330.0, 5.0) == "III"
    # region III at a low separation rate: -251.7 - 1.23*350 + 13.22*2 < 0 -> clamped to 0
    node = Node(m, T=350.0)
    node.bond()
    node.move(0.0, 1e-9)
    assert node.state(C_GC) == 0.0 and node.state(C_CLAMP) >= 1 and node.state(C_REG) == 1.0
    assert m.gc(350.0, 2.0) == 0.0


def test_threshold_bonding_slides_with_friction_first():
    """Below the bonding pressure the node slides with Coulomb friction (and heats); it bonds once
    its contact pressure reaches the threshold."""
    kn = 0.5 * 1e-12 / 1e-9 ** 2
    p_bond = kn * 2e-9 / A               # the pressure at 2 nm penetration
    node = Node(constant(bonding="threshold", bond_pressure=p_bond))
    node.move(0.0, -1e-9)                # 1 nm: pressure below the threshold
    for r in np.linspace(0, 50e-9, 20)[1:]:
        node.move(r, -1e-9)
    assert node.state(C_BOND) == 0.0 and node.friction > 0 and node.heat == pytest.approx(0.5 * node.friction)
    node.move(50e-9, -2.5e-9)            # above the threshold: bonds
    assert node.state(C_BOND) == 1.0


def test_perfect_bonding_never_damages():
    node = Node(constant(mode="perfect"))
    node.bond()
    zs = np.linspace(0, 3 * DF, 500)[1:]
    f = _path(node, np.zeros_like(zs), zs)
    assert node.state(C_D) == 0.0 and node.state(C_BOND) == 1.0
    assert -f[-1, 1] / A == pytest.approx(TAU / (0.5 * DF) * 3 * DF, rel=1e-9)   # K delta, unbroken


@pytest.mark.parametrize("change, match", [
    (dict(ratio=1.0), "delta_c/delta_f"),
    (dict(ratio=0.0), "delta_c/delta_f"),
    (dict(region_rule="pressure"), "region_rule"),
    (dict(mode="glue"), "mode"),
    (dict(bonding="threshold"), "threshold bonding needs"),
    (dict(latch_fraction=1.5), "latch_fraction"),
])
def test_bad_model_settings_name_the_field(change, match):
    with pytest.raises(AdhesionError, match=match):
        constant(**change)


@pytest.mark.parametrize("region, match", [
    (Region(-5.0, -1.0, 0.0, 0.5e-6), "negative for every temperature"),
    (Region(1.0, 0.0, 0.0, 0.0), "delta_f = 0.0 m must be > 0"),
    (Region(1.0, 0.0, 0.0, -1e-6), "must be > 0"),
    (Region(float("nan"), 0.0, 0.0, 1e-6), "c1 = nan is not a finite number"),
])
def test_bad_regions_name_the_value(region, match):
    with pytest.raises(AdhesionError, match=match):
        AdhesionModel(regions={"I": region, "III": Region(1.0, 0.0, 0.0, 1e-6)})


def test_json_round_trip_and_bad_files(tmp_path):
    import json
    m = table3()
    p = m.to_json(tmp_path / "a.json")
    back = AdhesionModel.from_json(p)
    assert back.regions == m.regions and back.region_rule == m.region_rule and back.ratio == m.ratio
    d = json.loads(p.read_text())
    assert d["regions"]["I"]["delta_f"] == {"value": pytest.approx(0.54), "unit": "um"}
    d["regions"]["I"]["delta_f"] = {"value": 0.54, "unit": "mm"}
    (tmp_path / "b.json").write_text(json.dumps(d))
    with pytest.raises(AdhesionError, match="b.json: region I: delta_f: unit 'mm'"):
        AdhesionModel.from_json(tmp_path / "b.json")
    d["regions"]["I"]["delta_f"] = 0.54
    (tmp_path / "c.json").write_text(json.dumps(d))
    with pytest.raises(AdhesionError, match="delta_f needs a unit"):
        AdhesionModel.from_json(tmp_path / "c.json")
    (tmp_path / "d.json").write_text("{not json")
    with pytest.raises(AdhesionError, match="not valid JSON"):
        AdhesionModel.from_json(tmp_path / "d.json")
    d = json.loads(p.read_text())
    d["ratio_delta_c_over_delta_f"] = 2
    (tmp_path / "e.json").write_text(json.dumps(d))
    with pytest.raises(AdhesionError, match="e.json: .*delta_c/delta_f = 2.0"):
        AdhesionModel.from_json(tmp_path / "e.json")
