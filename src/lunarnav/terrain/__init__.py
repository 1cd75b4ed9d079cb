"""Terrain: lunar DEMs, their stack by priority, horizon masks and terrain-blocked lines of sight.

A low layer (it imports only :mod:`lunarnav.core`; the sky may import it). One concern per
module:

* :mod:`~lunarnav.terrain.grid` -- a height grid and its map projection (simple cylindrical or
  polar stereographic on a sphere), cell centres, 3-D unit vectors <-> grid coordinates;
* :mod:`~lunarnav.terrain.checksums` -- the ``SHA256SUMS`` check on load;
* :mod:`~lunarnav.terrain.pds3` -- PDS3 ``IMG`` + ``LBL`` (LOLA LDEM products);
* :mod:`~lunarnav.terrain.netcdf_grid` -- NetCDF height grids in polar stereographic x, y;
* :mod:`~lunarnav.terrain.geotiff` -- GeoTIFF height tiles (polar stereographic or
  equirectangular on a sphere; the geo keys read from the raw tags, via ``tifffile``);
* :mod:`~lunarnav.terrain.stack` -- sources by priority (the finest covering source wins),
  height and gradient anywhere (C1 Catmull-Rom, blended at the edges), on 3-D vectors;
* :mod:`~lunarnav.terrain._interp_kernel` -- the compiled interpolation of the stack;
* :mod:`~lunarnav.terrain.horizon` -- compiled horizon masks with exact spherical curvature,
  as a function of azimuth and range;
* :mod:`~lunarnav.terrain.visibility` -- lines of sight blocked by terrain (centre or limb);
* :mod:`~lunarnav.terrain.height_bound` -- upper bounds of the heights over blocks of cells and
  of the elevation the terrain along a ray can reach (what the sky settles without rays);
* :mod:`~lunarnav.terrain.bundled` -- the data the project ships (LOLA LDEM_4, two south-pole
  grids) and the named south-pole sites.
* :mod:`~lunarnav.terrain.drape` -- tracks draped on a DEM (the height smoothed along the path,
  pitch and roll from the slope, the maximum-slope check, the traverse preset).

Heights are metres above the project's sphere ``R_MOON`` = 1737.4 km (the LOLA reference
radius); angles in radians. See ``docs/physics.md`` (terrain) and ``docs/architecture.md``.
"""
