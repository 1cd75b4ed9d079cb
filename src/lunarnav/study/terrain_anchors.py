"""South-pole terrain anchors: the published Earth-visible shares and sunlit fractions beside ours.

Theirs (the one home of these numbers):

* Bryant 2009 (IPN Progress Report 42-176): the best proposed south-pole base site sees the
  Earth 51 % of the time (a multi-year mean on a 40-m GSSR DEM);
* Sharpe & Schrunk 2003 (Adv. Space Res.): Malapert Mountain's summit (~86 S, 3 E) always has
  the Earth in view, and is sunlit 93 % of the lunar year;
* Gläser et al. 2014 (Icarus 243): Connecting Ridge is sunlit 92.27 % at 2 m and 95.65 % at
  10 m above ground over 19 years (20-m LOLA DTM).

Ours (:func:`terrain_shares`): the named sites of :mod:`lunarnav.terrain.bundled`, the stack
LDEM_4 + the 200-m south-pole grid, DE421 over ``years`` from ``epoch`` every ``step_h``
(:func:`lunarnav.sky.terrain_sky.site_visibility`), the Earth's or the Sun's centre (and its
limb), beside the smooth sphere. A share is "resolved" unless the mask toward the body is
set within two cells of the coarsest grid answering at the site (a 7.6-km cell cannot
resolve a near horizon); ``far_field`` is the share against the mask without that near
terrain. ``benchmarks/terrain.py`` prints them; :func:`lunarnav.report.published_table.terrain_rows`
turns them into rows of the published table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from lunarnav.core.constants import DEG
from lunarnav.io.atomic import atomic_path
from lunarnav.sky.terrain_sky import site_visibility
from lunarnav.terrain import bundled, horizon

__all__ = ["ANCHORS", "STACK", "TerrainAnchor", "terrain_shares", "write_shares", "read_shares"]

#: The DEMs of the shares (the 40-m grid's 100-140 m offset would make a false ramp at its seam).
STACK = ("LDEM_4", "south_pole_200m")


@dataclass(frozen=True)
class TerrainAnchor:
    """A published share at a south-pole site (``theirs`` a fraction; ``bound`` "always" = 1)."""

    source: str
    site: str  # a key of lunarnav.terrain.bundled.sites()
    body: str  # earth | sun
    height: float  # m above the terrain
    theirs: float  # fraction
    how: str


ANCHORS = (
    TerrainAnchor(
        "Sharpe & Schrunk 2003 (Adv. Space Res.)",
        "malapert",
        "earth",
        2.0,
        1.0,
        "Malapert Mountain's summit always has the Earth in view",
    ),
    TerrainAnchor(
        "Sharpe & Schrunk 2003 (Adv. Space Res.)",
        "malapert",
        "sun",
        2.0,
        0.93,
        "Malapert's summit sunlit 93 % of the lunar year",
    ),
    TerrainAnchor(
        "Bryant 2009 (IPN Progress Report 42-176)",
        "connecting-ridge",
        "earth",
        2.0,
        0.51,
        "direct-to-Earth visibility of the best proposed south-pole base site (multi-year mean, 40-m DEM)",
    ),
    TerrainAnchor(
        "Bryant 2009 (IPN Progress Report 42-176)",
        "shackleton-rim",
        "earth",
        2.0,
        0.51,
        "direct-to-Earth visibility of the best proposed south-pole base site (multi-year mean, 40-m DEM)",
    ),
    TerrainAnchor(
        "Gläser et al. 2014 (Icarus 243)",
        "connecting-ridge",
        "sun",
        2.0,
        0.9227,
        "Connecting Ridge sunlit at 2 m above ground over 19 years (20-m LOLA DTM)",
    ),
    TerrainAnchor(
        "Gläser et al. 2014 (Icarus 243)",
        "connecting-ridge",
        "sun",
        10.0,
        0.9565,
        "Connecting Ridge sunlit at 10 m above ground over 19 years (20-m LOLA DTM)",
    ),
)


def _set_range(mask, az):
    """Median range [m] at which the mask toward azimuths ``az`` reaches its final value."""
    n = len(mask.azimuth)
    i = np.unique(np.round(np.mod(az - mask.azimuth[0], 2 * np.pi) / (2 * np.pi / n)).astype(int) % n)
    k = np.argmax(mask.elevation[i] >= mask.horizon[i, None] - 1e-12, axis=1)
    return float(np.median(mask.range[k]))


def terrain_shares(epoch="2026-01-01T00:00:00Z", years=1.0, step_h=1.0, anchors=ANCHORS):
    """One dict per anchor: theirs, ours (smooth, centre, limb, far field), the site, DEM and span.

    Keys: ``source, site, body, height_m, theirs, how`` (the anchor), ``site_text, dem,
    cell_m, stack, span``, the shares ``smooth, centre, limb, far_field`` (fractions),
    ``near_set_m`` and ``resolved``.
    """
    stack = bundled.south_pole_stack(STACK)
    t = np.arange(0.0, years * 365.25 * 86400.0, step_h * 3600.0)
    sites = bundled.sites()
    grids = {g.name: g.cell_size for g in stack.grids}
    rows = []
    for a in anchors:
        site = sites[a.site]
        cell = grids[site["dem"]]
        m = horizon.horizon_mask(stack, site["lat"], site["lon"], a.height)
        far = horizon.horizon_mask(stack, site["lat"], site["lon"], a.height, min_range=2 * cell)
        c = site_visibility(m, epoch, t, a.body, "centre")
        limb = site_visibility(m, epoch, t, a.body, "limb")
        f = site_visibility(far, epoch, t, a.body, "centre")
        near = _set_range(m, c.azimuth[c.elevation > -10 * DEG])
        rows.append(
            {
                "source": a.source,
                "site": a.site,
                "body": a.body,
                "height_m": a.height,
                "theirs": a.theirs,
                "how": a.how,
                "site_text": f"{horizon.describe_site(site['lat'], site['lon'])}, {site['height']:.0f} m "
                f"({site['how']})",
                "dem": site["dem"],
                "cell_m": cell,
                "stack": "+".join(STACK),
                "span": f"DE421 {epoch} + {years:g} yr every {step_h:g} h",
                "smooth": c.share_smooth,
                "centre": c.share,
                "limb": limb.share,
                "far_field": f.share,
                "near_set_m": near,
                "resolved": bool(near >= 2 * cell),
            }
        )
    return rows


def write_shares(rows, path):
    """The shares as CSV (one row per anchor, the keys of :func:`terrain_shares`), atomically."""
    with atomic_path(path) as tmp:
        pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.10g")


def read_shares(path):
    """:func:`write_shares` back to the list of dicts of :func:`terrain_shares`."""
    df = pd.read_csv(path)
    return [{**r, "resolved": bool(r["resolved"])} for r in df.to_dict("records")]
