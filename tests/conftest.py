"""Shared helpers for the physics, solver, property and benchmark suites; the session's
Dask cluster; xdist groups as pytest 9 reads them; the check that no test leaves a
process running (leaks.py; process helpers: support.py).

Unit factors are the exact definitions of the paper's units: 1 kgf = 9.80665 N,
1 kgf/cm² = 98.0665 kPa.
"""

from dataclasses import fields

import numpy as np
import pytest

from terra import Soil, Tire

KGF = 9.80665                 # N
KGF_CM2 = 98066.5             # Pa
CM = 0.01                     # m


def random_cases(rng, n):
    """``n`` valid random cases as (Tire, Soil, load, slip), every state well represented.

    Sizes, pressures and soils span and exceed the paper's Tables 1–2; the hard-ground
    constants are the torus estimate of docs/model.md (α = 1, δ0 = 0, a1 = 1/(π√(Db))) with
    R0/W on rigid ground given directly. The load is drawn relative to the soil's scale
    r b q, so some cases are firm and some immobilised, and capped so δ < r/2.
    """
    diameter = rng.uniform(0.6, 2.0, n)
    width = diameter * rng.uniform(0.15, 0.7, n)
    radius = 0.5 * diameter
    inflation = rng.uniform(0.3, 4.0, n) * KGF_CM2
    carcass = rng.uniform(0.0, 1.0, n) * KGF_CM2
    q = rng.uniform(0.4, 4.0, n) * KGF_CM2
    adhesion = rng.uniform(0.0, 0.5, n) * KGF_CM2
    friction = np.radians(rng.uniform(0.0, 40.0, n))
    modulus = rng.uniform(0.3, 3.0, n) * CM
    a1 = 1.0 / (np.pi * np.sqrt(diameter * width))
    load = radius * width * q * np.exp(rng.uniform(np.log(0.01), np.log(4.0), n))
    load = np.minimum(load, 0.5 * radius * (carcass + inflation) / a1)
    slip = np.where(rng.random(n) < 0.3, 0.0, np.where(rng.random(n) < 0.3, 1.0,
                                                       rng.random(n)))
    tire = Tire(diameter, width, inflation, carcass, deflection_offset=np.zeros(n),
                deflection_coefficient=a1, deflection_exponent=np.ones(n),
                rigid_rolling_resistance_coefficient=rng.uniform(0.01, 0.05, n))
    soil = Soil(q, adhesion, friction, modulus)
    return tire, soil, load, slip


def take(tire, soil, load, slip, index):
    """The cases ``index`` (an int gives scalars) of arrays built by :func:`random_cases`."""
    shape = np.shape(load)

    def pick(obj):
        return type(obj)(*(np.broadcast_to(getattr(obj, f.name), shape)[index]
                           for f in fields(obj)))
    return pick(tire), pick(soil), np.asarray(load)[index], np.asarray(slip)[index]


def random_cases_file(path, n, seed, bad_every=0):
    """A synthetic cases CSV of *n* rows: bundled tire and soil ids, pressure, load, slip.

    The layout of benchmarks/bench_predict.py's file; with *bad_every*, every such row
    gets a load of -1 kgf (refused). Returns *path*.
    """
    import pandas as pd

    from terra.io import paper

    rng = np.random.default_rng(seed)
    tires = np.array(paper.tire_ids(), dtype=object)
    soils = np.array(paper.soil_ids(), dtype=object)
    frame = pd.DataFrame({
        "tire": tires[rng.integers(0, len(tires), n)],
        "soil": soils[rng.integers(0, len(soils), n)],
        "inflation_pressure [kgf/cm**2]": rng.uniform(0.8, 3.0, n),
        "load [kgf]": rng.uniform(1500.0, 5000.0, n),
        "slip [-]": rng.uniform(0.0, 1.0, n),
    })
    if bad_every:
        frame.loc[::bad_every, "load [kgf]"] = -1.0
    frame.to_csv(path, index=False)
    return path


@pytest.fixture
def rng():
    return np.random.default_rng(19770191)


def pytest_configure(config):
    """Every process started by a test is stopped by it: a run that leaves one fails
    (leaks.py)."""
    import leaks

    config.pluginmanager.register(leaks.LeakPlugin(config), "terra-leaked-processes")

    # Report builds fork their workers from a fork server, whose socket's folder is made
    # once per process in $TMPDIR as it is then: made now, before a test points $TMPDIR at
    # a folder of its own that it then removes.
    import multiprocessing.util

    multiprocessing.util.get_temp_dir()


def pytest_sessionfinish(session):
    from support import remove_short_tmpdirs

    remove_short_tmpdirs()


#: The install test's weight in the order work is handed out: a wheel, a fresh virtual
#: environment and a report from it cost about as much as four other slow tests.
INSTALL_COST = 4.0


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config, items):
    """``--dist loadgroup`` under pytest 9: name each test's xdist group in its node id.

    pytest-xdist 3.8 marks a test of ``xdist_group("g")`` by appending "@g" to
    ``item._nodeid``, which pytest 9 no longer reads (a node's id is ``item._id``): every
    test would be scheduled alone, and a module's costly fixtures built in both workers.
    This does it the new way, once (not where xdist already did).

    The work units (a group, or a test alone) are then put in the order xdist hands them
    out (``--no-loadscope-reorder``): the costliest first, so that no long one is left to
    run alone at the end while the other worker idles. A unit's cost is its count of
    slow tests, the install test (a fresh virtual environment) counting as
    :data:`INSTALL_COST`. (Tests of one module with a module-scoped fixture are all in one
    group, in their order.)
    """
    if not (hasattr(config, "workerinput") and config.getvalue("loadgroup")):
        return
    from _pytest.nodeid import NodeId

    units = {}
    for item in items:
        groups = sorted({str(m.args[0] if m.args else m.kwargs.get("name", "default"))
                         for m in item.iter_markers("xdist_group")})
        suffix = "@" + "_".join(groups)
        if groups and not item.nodeid.endswith(suffix):
            item._id = NodeId.parse(item.nodeid + suffix)
        units.setdefault(suffix if groups else item.nodeid, []).append(item)

    def cost(unit):
        return sum(INSTALL_COST if i.get_closest_marker("install") else
                   1.0 if i.get_closest_marker("slow") else 0.0 for i in unit)

    items[:] = [i for unit in sorted(units.values(), key=cost, reverse=True) for i in unit]


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """One Dask scheduler and two single-threaded worker processes for the session, with
    a $TMPDIR of their own (``.tmpdir``), where their staging folders can be watched.

    Every module that uses it is in ``xdist_group("dask")``: one xdist worker runs them
    all, and so starts one cluster, not one per module or per worker.
    """
    pytest.importorskip("distributed", reason="Dask's distributed scheduler is not "
                        "installed: pip install 'dask[distributed]' (pinned in environment.txt)")
    from dask_cluster import dask_cluster as start_cluster

    from support import short_tmpdir

    folder = tmp_path_factory.mktemp("dask")
    with start_cluster(folder, n_workers=2, tmpdir=short_tmpdir(folder)) as cluster:
        yield cluster
