"""Sub-grid lubrication: the part of the film force between the disc and the wall that the
grid does not resolve, added to the body's equation when the scene asks for it
(``[lubrication]``; absent, nothing here is built and the solver is unchanged).

The exact Stokes force on a cylinder of radius ``R`` moving toward a plane wall at gap
``h`` with speed ``V`` is ``-mu V f(h/R)`` per unit length, ``f`` Jeffrey & Onishi's
resistance (``theory.lubrication``, exact; the seed's eq. Flub is its leading term). The
volume-fraction IBM resolves ``r(s) mu V f``, where ``r`` depends on ``s = h/Delta`` alone,
the cells of side ``Delta`` across the gap (``verification/film_calibration.py`` measures it
on the frozen-gap Stokes problem; ``lubrication-correction`` checks it on other grids):
``r -> 0`` when the gap is a fraction of a cell, ``r ~ 1 - 0.45/s`` far from the wall. The
correction adds what is missing and nothing the grid already has:

    F_film(h, V) = -c(h) V,   c(h) = mu f(h_e/R) (1 - r(h_e/Delta)),  h_e = max(h, eta R),

below the activation gap ``h_a = n_a Delta`` (``activation_cells``), zero above it. It
saturates at the contact cut-off ``eta R``: by default (``contact_damping = "cutoff"``) in
contact the film's damping stays ``c(eta R)`` and the spring takes over, as in the seed.
With ``contact_damping = "gap"`` it acts in contact at the actual gap ``eta R + delta_n``
(``delta_n <= 0`` the spring's compression; :meth:`FilmCorrection.contact_coefficient`), as
the resolved DNS's film does: the fluid does not know the cut-off. Saturated, a soft
contact (``alpha = 4``), whose gap closes well below ``eta R``, keeps 0.017-0.020 more of
its speed than the resolved DNS once the grid no longer over-dissipates the contact (the
neck band below; ``coarse-rebound``). Normal motion only: the scene must move the body
along y alone (the tangential and rotational film forces are not corrected).

The body integrates it in sub-steps in the gap and as a constant damping during contact
(``core.body``). In the sub-steps the body's mass carries the film's inertia that the grid
does not resolve (:meth:`FilmCorrection.added_mass`, ``[lubrication] film_inertia``): the
wall's share of potential flow's added mass, ``(C(h) - 1) rho_f pi R^2``, in the same share
``1 - r`` as the viscous force. A decelerating film pushes the body on (the resolved DNS's
film force is 0.75-0.83 of Jeffrey & Onishi's near contact); without it a corrected rebound
on 30 cells per diameter missed the seed-resolution DNS's ``e`` by up to 0.035 near
``St_c``, with it by at most 0.014 (measured over 8 of ``rebound-st-sweep``'s points). The
``(1/2) m_a' u^2`` term of potential flow is not included (a few per cent of the film force
near contact), nor the added mass during the contact, which keeps the body's own.

Where the gap is below a cell, the immersed boundary leaves the first rows of cells at the
wall unforced (``unforced_wall_rows``, default 1; ``core.ibm.DiscIBM``): forced to the
body's velocity, a row the gap does not fit in acts as a piston against the wall, the
projection holds its fluid in, and the suction on the body grows as the time step shrinks
(on the seed scene at 15 cells per diameter, the contact part ``-V_r/V_c`` was 0.60, 0.35 and
0.07 at 40, 80 and 160 steps per contact, with or without the correction; 0.92-0.93 with the
row unforced, 0.93 resolved). ``r`` is measured with as many unforced rows as the scene has.

The correction models the film's normal viscous force, not the inviscid lateral flow out of
and back into the neck (``|x| ~ sqrt(2 eta) R``) when the body reverses in a contact. On the
body's cells that flow dissipates: at 15 cells per diameter the corrected rebound's contact
part ``-V_r/V_c`` fell 0.02 short of the resolved DNS's, and with the resolved DNS's wall
band but the body's cells in x over the neck the DNS itself falls as short; it follows the
neck's x cells alone (``coarse-rebound``, T-CRB-4). ``[lubrication]
neck_cells_per_radius`` gives a grid without the wall band that band in x. The grid then
resolves more of the film (``r`` at ``s = 1``: 0.755 against 0.571 on square cells, 15
cells per diameter), and ``r`` is no longer a function of ``s`` alone: it depends on the
cells per diameter, and under a coarse cell row the band's thin columns make it oscillate
with the disc's lowest point's place in its row (a period of one cell in ``s``, +-0.025 at
``s`` = 2-3 on 15 cells per diameter). It is measured per grid on the frozen-gap problem
with the band, every eighth of a cell up to 8 cells (:data:`NECK_RESOLVED_FRACTION`,
``python -m verification.film_calibration 1 --neck N --cpd C``), and interpolated linearly
in the cell size between the measured grids (``lubrication-correction`` checks it on a
grid between them, T-LUBC-6).

This is the one module of the solver that needs a reference formula: Jeffrey & Onishi's
resistance (``theory.lubrication``), which the correction adds to the DNS's force.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from core.grid import neck_half_width
from theory.added_mass import coefficient_at
from theory.lubrication import FORCES

# r(s) = F_grid/F_JO at s = h/Delta cells across the gap, measured by
# ``python -m verification.film_calibration ROWS`` (uniform square cells Delta = R/25 near
# the gap, box 160 R, steady Stokes), per number of unforced wall rows (the IBM's
# ``unforced_wall_rows``): 1, the default of a corrected scene (core of 2026-12-18), and 0,
# the IBM forcing every row (core of 2026-12-17). They differ only where the disc reaches
# into the first row (s < 1)
RESOLVED_FRACTION = {
    1: (
        (0.005, 0.00046), (0.01, 0.00129), (0.02, 0.00361), (0.03, 0.00659), (0.05, 0.01397),
        (0.07, 0.02282), (0.1, 0.03816), (0.15, 0.06769), (0.2, 0.10057), (0.3, 0.17137),
        (0.5, 0.31463), (0.7, 0.43951), (1.0, 0.57078), (1.5, 0.69270), (2.0, 0.76976),
        (3.0, 0.84863), (4.0, 0.88844), (6.0, 0.92707), (8.0, 0.94546), (12.0, 0.96295),
        (16.0, 0.97131), (24.0, 0.97943),
    ),
    0: (
        (0.005, 0.00086), (0.01, 0.00235), (0.02, 0.00632), (0.03, 0.01115), (0.05, 0.02244),
        (0.07, 0.03514), (0.1, 0.05581), (0.15, 0.09256), (0.2, 0.13038), (0.3, 0.20489),
        (0.5, 0.33942), (0.7, 0.44924), (1.0, 0.57078), (1.5, 0.69270), (2.0, 0.76976),
        (3.0, 0.84863), (4.0, 0.88844), (6.0, 0.92707), (8.0, 0.94546), (12.0, 0.96295),
        (16.0, 0.97131), (24.0, 0.97943),
    ),
}
# r(s) on a corrected grid with the neck band (``[lubrication] neck_cells_per_radius``):
# square cells Delta = 2R/cpd, x cells R/N over |x| < 0.3 R (NECK_HALF_WIDTH), box 160 R,
# one unforced row, steady Stokes: ``python -m verification.film_calibration 1 --neck N
# --cpd C`` (core of 2026-12-18), keyed by (cells per diameter, N)
NECK_HALF_WIDTH = 0.3  # in R: the band's half-width the tables were measured with
NECK_RESOLVED_FRACTION = {
    (10, 50.0): (
        (0.005, 0.00058), (0.01, 0.00163), (0.02, 0.00457), (0.03, 0.00834), (0.05, 0.01773),
        (0.07, 0.02899), (0.1, 0.04856), (0.15, 0.08632), (0.2, 0.12846), (0.3, 0.22045),
        (0.5, 0.41217), (0.6, 0.50358), (0.7, 0.58900), (0.8, 0.66678), (0.9, 0.73549),
        (1, 0.79499), (1.125, 0.85634), (1.25, 0.90269), (1.375, 0.93637), (1.5, 0.95626),
        (1.625, 0.95974), (1.75, 0.94454), (1.875, 0.91720), (2, 0.91584), (2.125, 0.93694),
        (2.25, 0.95239), (2.375, 0.96371), (2.5, 0.97017), (2.625, 0.97063), (2.75, 0.96391),
        (2.875, 0.95040), (3, 0.94759), (3.125, 0.95786), (3.25, 0.96525), (3.375, 0.97079),
        (3.5, 0.97394), (3.625, 0.97403), (3.75, 0.97037), (3.875, 0.96246), (4, 0.96028),
        (4.125, 0.96639), (4.25, 0.97075), (4.375, 0.97410), (4.5, 0.97602), (4.625, 0.97606),
        (4.75, 0.97377), (4.875, 0.96855), (5, 0.96690), (5.125, 0.97104), (5.25, 0.97397),
        (5.375, 0.97626), (5.5, 0.97759), (5.625, 0.97762), (5.75, 0.97604), (5.875, 0.97230),
        (6, 0.97104), (6.125, 0.97406), (6.25, 0.97621), (6.375, 0.97791), (6.5, 0.97890),
        (6.625, 0.97893), (6.75, 0.97777), (6.875, 0.97492), (7, 0.97388), (7.125, 0.97625),
        (7.25, 0.97792), (7.375, 0.97925), (7.5, 0.98004), (7.625, 0.98006), (7.75, 0.97916),
        (7.875, 0.97689), (8, 0.97603), (10, 0.97906), (12, 0.98114), (16, 0.98390), (24, 0.98697),
    ),
    (14, 50.0): (
        (0.005, 0.00055), (0.01, 0.00155), (0.02, 0.00435), (0.03, 0.00793), (0.05, 0.01686),
        (0.07, 0.02757), (0.1, 0.04618), (0.15, 0.08218), (0.2, 0.12243), (0.3, 0.21035),
        (0.5, 0.39399), (0.6, 0.48187), (0.7, 0.56381), (0.8, 0.63880), (0.9, 0.70512),
        (1, 0.76256), (1.125, 0.82150), (1.25, 0.86687), (1.375, 0.89816), (1.5, 0.91423),
        (1.625, 0.91290), (1.75, 0.89812), (1.875, 0.88454), (2, 0.89298), (2.125, 0.91328),
        (2.25, 0.92889), (2.375, 0.93942), (2.5, 0.94466), (2.625, 0.94307), (2.75, 0.93563),
        (2.875, 0.92784), (3, 0.93018), (3.125, 0.93982), (3.25, 0.94737), (3.375, 0.95243),
        (3.5, 0.95504), (3.625, 0.95404), (3.75, 0.94977), (3.875, 0.94506), (4, 0.94599),
        (4.125, 0.95154), (4.25, 0.95598), (4.375, 0.95897), (4.5, 0.96062), (4.625, 0.96001),
        (4.75, 0.95725), (4.875, 0.95415), (5, 0.95461), (5.125, 0.95823), (5.25, 0.96119),
        (5.375, 0.96319), (5.5, 0.96438), (5.625, 0.96398), (5.75, 0.96205), (5.875, 0.95985),
        (6, 0.96012), (6.125, 0.96268), (6.25, 0.96482), (6.375, 0.96628), (6.5, 0.96720),
        (6.625, 0.96693), (6.75, 0.96549), (6.875, 0.96384), (7, 0.96401), (7.125, 0.96593),
        (7.25, 0.96757), (7.375, 0.96870), (7.5, 0.96944), (7.625, 0.96925), (7.75, 0.96813),
        (7.875, 0.96684), (8, 0.96694), (10, 0.97115), (12, 0.97409), (16, 0.97800), (24, 0.98234),
    ),
    (15, 50.0): (
        (0.005, 0.00054), (0.01, 0.00153), (0.02, 0.00430), (0.03, 0.00785), (0.05, 0.01669),
        (0.07, 0.02731), (0.1, 0.04573), (0.15, 0.08131), (0.2, 0.12118), (0.3, 0.20822),
        (0.5, 0.39004), (0.6, 0.47702), (0.7, 0.55851), (0.8, 0.63241), (0.9, 0.69822),
        (1, 0.75516), (1.125, 0.81404), (1.25, 0.85876), (1.375, 0.88958), (1.5, 0.90422),
        (1.625, 0.90185), (1.75, 0.88841), (1.875, 0.87722), (2, 0.88731), (2.125, 0.90808),
        (2.25, 0.92347), (2.375, 0.93406), (2.5, 0.93851), (2.625, 0.93619), (2.75, 0.92926),
        (2.875, 0.92231), (3, 0.92560), (3.125, 0.93576), (3.25, 0.94320), (3.375, 0.94840),
        (3.5, 0.95043), (3.625, 0.94889), (3.75, 0.94490), (3.875, 0.94055), (4, 0.94208),
        (4.125, 0.94810), (4.25, 0.95250), (4.375, 0.95565), (4.5, 0.95683), (4.625, 0.95578),
        (4.75, 0.95319), (4.875, 0.95026), (5, 0.95115), (5.125, 0.95518), (5.25, 0.95814),
        (5.375, 0.96030), (5.5, 0.96109), (5.625, 0.96033), (5.75, 0.95852), (5.875, 0.95640),
        (6, 0.95698), (6.125, 0.95991), (6.25, 0.96207), (6.375, 0.96367), (6.5, 0.96425),
        (6.625, 0.96367), (6.75, 0.96231), (6.875, 0.96070), (7, 0.96111), (7.125, 0.96336),
        (7.25, 0.96504), (7.375, 0.96630), (7.5, 0.96675), (7.625, 0.96629), (7.75, 0.96523),
        (7.875, 0.96394), (8, 0.96424), (10, 0.96876), (12, 0.97192), (16, 0.97614), (24, 0.98086),
    ),
    (20, 50.0): (
        (0.005, 0.00052), (0.01, 0.00148), (0.02, 0.00415), (0.03, 0.00757), (0.05, 0.01609),
        (0.07, 0.02633), (0.1, 0.04412), (0.15, 0.07848), (0.2, 0.11698), (0.3, 0.20112),
        (0.5, 0.37705), (0.6, 0.46131), (0.7, 0.53992), (0.8, 0.61177), (0.9, 0.67551),
        (1, 0.73045), (1.125, 0.78646), (1.25, 0.82810), (1.375, 0.85376), (1.5, 0.86348),
        (1.625, 0.86112), (1.75, 0.85535), (1.875, 0.85500), (2, 0.87027), (2.125, 0.89014),
        (2.25, 0.90473), (2.375, 0.91319), (2.5, 0.91539), (2.625, 0.91271), (2.75, 0.90866),
        (2.875, 0.90680), (3, 0.91311), (3.125, 0.92271), (3.25, 0.92976), (3.375, 0.93369),
        (3.5, 0.93444), (3.625, 0.93267), (3.75, 0.93016), (3.875, 0.92882), (4, 0.93227),
        (4.125, 0.93785), (4.25, 0.94197), (4.375, 0.94422), (4.5, 0.94455), (4.625, 0.94337),
        (4.75, 0.94172), (4.875, 0.94082), (5, 0.94304), (5.125, 0.94671), (5.25, 0.94943),
        (5.375, 0.95088), (5.5, 0.95106), (5.625, 0.95023), (5.75, 0.94907), (5.875, 0.94846),
        (6, 0.95004), (6.125, 0.95265), (6.25, 0.95459), (6.375, 0.95561), (6.5, 0.95572),
        (6.625, 0.95512), (6.75, 0.95425), (6.875, 0.95382), (7, 0.95502), (7.125, 0.95699),
        (7.25, 0.95846), (7.375, 0.95922), (7.5, 0.95929), (7.625, 0.95883), (7.75, 0.95816),
        (7.875, 0.95785), (8, 0.95880), (10, 0.96423), (12, 0.96802), (16, 0.97306), (24, 0.97864),
    ),
    (21, 50.0): (
        (0.005, 0.00052), (0.01, 0.00147), (0.02, 0.00414), (0.03, 0.00755), (0.05, 0.01605),
        (0.07, 0.02626), (0.1, 0.04399), (0.15, 0.07828), (0.2, 0.11670), (0.3, 0.20060),
        (0.5, 0.37613), (0.6, 0.46002), (0.7, 0.53861), (0.8, 0.61019), (0.9, 0.67364),
        (1, 0.72803), (1.125, 0.78365), (1.25, 0.82434), (1.375, 0.84904), (1.5, 0.85840),
        (1.625, 0.85667), (1.75, 0.85265), (1.875, 0.85391), (2, 0.86962), (2.125, 0.88950),
        (2.25, 0.90369), (2.375, 0.91174), (2.5, 0.91383), (2.625, 0.91126), (2.75, 0.90807),
        (2.875, 0.90697), (3, 0.91348), (3.125, 0.92314), (3.25, 0.92994), (3.375, 0.93366),
        (3.5, 0.93440), (3.625, 0.93260), (3.75, 0.93063), (3.875, 0.92974), (4, 0.93327),
        (4.125, 0.93891), (4.25, 0.94285), (4.375, 0.94496), (4.5, 0.94532), (4.625, 0.94408),
        (4.75, 0.94281), (4.875, 0.94221), (5, 0.94447), (5.125, 0.94817), (5.25, 0.95074),
        (5.375, 0.95210), (5.5, 0.95231), (5.625, 0.95142), (5.75, 0.95054), (5.875, 0.95016),
        (6, 0.95174), (6.125, 0.95438), (6.25, 0.95620), (6.375, 0.95715), (6.5, 0.95730),
        (6.625, 0.95662), (6.75, 0.95598), (6.875, 0.95573), (7, 0.95692), (7.125, 0.95891),
        (7.25, 0.96027), (7.375, 0.96098), (7.5, 0.96108), (7.625, 0.96054), (7.75, 0.96007),
        (7.875, 0.95989), (8, 0.96083), (10, 0.96642), (12, 0.97027), (16, 0.97531), (24, 0.98074),
    ),
    (28, 50.0): (
        (0.005, 0.00051), (0.01, 0.00143), (0.02, 0.00401), (0.03, 0.00732), (0.05, 0.01556),
        (0.07, 0.02546), (0.1, 0.04266), (0.15, 0.07588), (0.2, 0.11311), (0.3, 0.19453),
        (0.5, 0.36462), (0.6, 0.44615), (0.7, 0.52192), (0.8, 0.59052), (0.9, 0.65071),
        (1, 0.70193), (1.125, 0.75220), (1.25, 0.78696), (1.375, 0.80711), (1.5, 0.81703),
        (1.625, 0.82194), (1.75, 0.82590), (1.875, 0.83466), (2, 0.85286), (2.125, 0.87082),
        (2.25, 0.88262), (2.375, 0.88854), (2.5, 0.89063), (2.625, 0.89126), (2.75, 0.89148),
        (2.875, 0.89390), (3, 0.90200), (3.125, 0.91061), (3.25, 0.91613), (3.375, 0.91863),
        (3.5, 0.91929), (3.625, 0.91949), (3.75, 0.91941), (3.875, 0.92043), (4, 0.92493),
        (4.125, 0.92986), (4.25, 0.93297), (4.375, 0.93429), (4.5, 0.93457), (4.625, 0.93474),
        (4.75, 0.93470), (4.875, 0.93528), (5, 0.93815), (5.125, 0.94131), (5.25, 0.94329),
        (5.375, 0.94409), (5.5, 0.94423), (5.625, 0.94441), (5.75, 0.94443), (5.875, 0.94483),
        (6, 0.94683), (6.125, 0.94901), (6.25, 0.95037), (6.375, 0.95090), (6.5, 0.95098),
        (6.625, 0.95117), (6.75, 0.95123), (6.875, 0.95154), (7, 0.95301), (7.125, 0.95461),
        (7.25, 0.95560), (7.375, 0.95598), (7.5, 0.95603), (7.625, 0.95621), (7.75, 0.95628),
        (7.875, 0.95654), (8, 0.95768), (10, 0.96431), (12, 0.96884), (16, 0.97469), (24, 0.98082),
    ),
    (30, 50.0): (
        (0.005, 0.00050), (0.01, 0.00142), (0.02, 0.00398), (0.03, 0.00726), (0.05, 0.01543),
        (0.07, 0.02524), (0.1, 0.04229), (0.15, 0.07527), (0.2, 0.11219), (0.3, 0.19291),
        (0.5, 0.36175), (0.6, 0.44230), (0.7, 0.51731), (0.8, 0.58505), (0.9, 0.64434),
        (1, 0.69412), (1.125, 0.74289), (1.25, 0.77640), (1.375, 0.79658), (1.5, 0.80763),
        (1.625, 0.81355), (1.75, 0.81921), (1.875, 0.82960), (2, 0.84755), (2.125, 0.86505),
        (2.25, 0.87642), (2.375, 0.88258), (2.5, 0.88539), (2.625, 0.88614), (2.75, 0.88700),
        (2.875, 0.89029), (3, 0.89816), (3.125, 0.90662), (3.25, 0.91202), (3.375, 0.91482),
        (3.5, 0.91600), (3.625, 0.91605), (3.75, 0.91620), (3.875, 0.91770), (4, 0.92199),
        (4.125, 0.92689), (4.25, 0.93002), (4.375, 0.93164), (4.5, 0.93232), (4.625, 0.93226),
        (4.75, 0.93228), (4.875, 0.93314), (5, 0.93580), (5.125, 0.93898), (5.25, 0.94105),
        (5.375, 0.94214), (5.5, 0.94261), (5.625, 0.94254), (5.75, 0.94252), (5.875, 0.94308),
        (6, 0.94489), (6.125, 0.94713), (6.25, 0.94861), (6.375, 0.94941), (6.5, 0.94978),
        (6.625, 0.94972), (6.75, 0.94968), (6.875, 0.95008), (7, 0.95139), (7.125, 0.95305),
        (7.25, 0.95418), (7.375, 0.95481), (7.5, 0.95510), (7.625, 0.95504), (7.75, 0.95501),
        (7.875, 0.95530), (8, 0.95628), (10, 0.96325), (12, 0.96800), (16, 0.97412), (24, 0.98052),
    ),
}
MODELS = ("jeffrey-onishi",)
CONTACT_DAMPINGS = ("cutoff", "gap")


def _resolved_fraction_function(table):
    s, r = (np.array(v, dtype=float) for v in zip(*table, strict=True))
    inner = PchipInterpolator(np.log(s), np.log(r), extrapolate=False)
    lo_slope = math.log(r[1] / r[0]) / math.log(s[1] / s[0])  # r ~ s^p below the table
    hi_gap = 1.0 - r[-1]  # 1 - r ~ 1/s above it

    def fraction(x: float) -> float:
        if x <= 0.0:
            return 0.0
        if x < s[0]:
            return float(r[0] * (x / s[0]) ** lo_slope)
        if x > s[-1]:
            return float(1.0 - hi_gap * s[-1] / x)
        return float(math.exp(inner(math.log(x))))

    return fraction


_FRACTIONS = {rows: _resolved_fraction_function(t) for rows, t in RESOLVED_FRACTION.items()}
_NECK_FRACTIONS: dict[float, list[tuple[float, object]]] = {}
for (_cpd, _n), _table in sorted(NECK_RESOLVED_FRACTION.items()):
    _NECK_FRACTIONS.setdefault(_n, []).append((float(_cpd), _resolved_fraction_function(_table)))


def resolved_fraction(x: float, unforced_wall_rows: int = 1) -> float:
    """The grid's share ``r(s)`` of the exact film force at ``x = s = h/Delta`` cells across
    the gap, the IBM leaving ``unforced_wall_rows`` rows unforced (table
    :data:`RESOLVED_FRACTION`, monotone cubic in log-log; power law below it, ``1 - c/s``
    above)."""
    f = _FRACTIONS.get(unforced_wall_rows)
    if f is None:
        raise ValueError(f"resolved_fraction: no table for unforced_wall_rows = "
                         f"{unforced_wall_rows!r}; measured for {sorted(_FRACTIONS)}")
    return f(x)


@functools.cache
def neck_fraction_function(cells_per_diameter: float, neck_cells_per_radius: float):
    """``r(s)`` on a corrected grid of ``cells_per_diameter`` with the neck band of
    ``neck_cells_per_radius`` (:data:`NECK_RESOLVED_FRACTION`, one unforced row): the
    measured grid's table, or between two measured grids linear in the cell size ``Delta =
    2R/cpd``. Chosen once per grid (the film evaluates it every sub-step). ValueError,
    naming the limit and the fix, for a band or grid without a measured table."""
    where = f"neck_cells_per_radius = {neck_cells_per_radius:g}"
    grids = _NECK_FRACTIONS.get(float(neck_cells_per_radius))
    if grids is None:
        raise ValueError(f"{where}: r(s) with the neck band is measured for "
                         f"neck_cells_per_radius in {sorted(_NECK_FRACTIONS)}")
    cpd = float(cells_per_diameter)
    lo, hi = grids[0][0], grids[-1][0]
    if not lo * (1.0 - 1e-9) <= cpd <= hi * (1.0 + 1e-9):
        raise ValueError(f"{where}: r(s) with the neck band is measured on {lo:g} to {hi:g} "
                         f"cells per diameter, this grid has {cpd:.4g}: set [grid] "
                         f"cells_per_diameter within that range, or neck_cells_per_radius = 0")
    for (c0, f0), (c1, f1) in zip(grids, grids[1:], strict=False):
        if abs(cpd - c0) <= 1e-9 * c0:
            return f0
        if c0 < cpd < c1:
            w = (1.0 / c0 - 1.0 / cpd) / (1.0 / c0 - 1.0 / c1)  # linear in Delta ~ 1/cpd

            def between(x: float, f0=f0, f1=f1, w=w) -> float:
                return (1.0 - w) * f0(x) + w * f1(x)

            return between
    return grids[-1][1]


def neck_resolved_fraction(x: float, cells_per_diameter: float,
                           neck_cells_per_radius: float) -> float:
    """``r(s)`` at ``x = s = h/Delta`` (:func:`neck_fraction_function`)."""
    return neck_fraction_function(float(cells_per_diameter), float(neck_cells_per_radius))(x)


def check_neck_band(neck_cells_per_radius: float, cells_per_diameter: float, eta: float,
                    unforced_wall_rows: int = 1) -> None:
    """ValueError (naming the limit and the fix) unless the neck band's ``r(s)`` was
    measured for this grid: one unforced wall row, the band's half-width
    :data:`NECK_HALF_WIDTH` (``core.grid.neck_half_width``: eta <= 0.01125) and a measured
    band and range of cells per diameter (:func:`neck_fraction_function`)."""
    where = f"neck_cells_per_radius = {neck_cells_per_radius:g}"
    if unforced_wall_rows != 1:
        raise ValueError(f"{where}: r(s) with the neck band is measured with 1 unforced wall "
                         f"row, not {unforced_wall_rows}; set unforced_wall_rows = 1")
    half = neck_half_width(1.0, eta)
    if abs(half - NECK_HALF_WIDTH) > 1e-12:
        raise ValueError(f"{where}: at eta = {eta:g} the neck band is {half:.3g} R wide; r(s) "
                         f"is measured with {NECK_HALF_WIDTH:g} R, which needs eta <= "
                         f"{NECK_HALF_WIDTH ** 2 / 8:g}; set neck_cells_per_radius = 0")
    neck_fraction_function(float(cells_per_diameter), float(neck_cells_per_radius))


@dataclass(frozen=True)
class FilmCorrection:
    """The correction of a scene: fluid viscosity ``mu``, body ``radius``, contact cut-off
    ``eta`` (so the saturation gap is ``eta R``), the cell side ``spacing`` at the gap and
    ``activation_cells`` (``h_a = activation_cells * spacing``); ``unforced_wall_rows``, the
    rows the IBM leaves unforced (the table of ``r`` measured with as many). SI units."""

    mu: float
    radius: float
    eta: float
    spacing: float
    activation_cells: float
    unforced_wall_rows: int = 1
    rho_f: float = 0.0  # the fluid's density for the film's inertia (0: none)
    neck_cells_per_radius: float = 0.0  # the grid's neck band (0: square cells there)
    contact_damping: str = "cutoff"  # in contact: c(eta R) ("cutoff") or c(actual gap) ("gap")

    def __post_init__(self) -> None:
        for name in ("mu", "radius", "eta", "spacing", "activation_cells"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"FilmCorrection.{name} must be finite and > 0; got {v!r}")
        if not (math.isfinite(self.rho_f) and self.rho_f >= 0.0):
            raise ValueError(f"FilmCorrection.rho_f must be finite and >= 0; got "
                             f"{self.rho_f!r}")
        if self.unforced_wall_rows not in RESOLVED_FRACTION:
            raise ValueError(f"FilmCorrection.unforced_wall_rows = {self.unforced_wall_rows!r}:"
                             f" r(s) is measured for {sorted(RESOLVED_FRACTION)}")
        if self.neck_cells_per_radius > 0.0:
            self._check_neck()
        if self.contact_damping not in CONTACT_DAMPINGS:
            raise ValueError(f"FilmCorrection.contact_damping = {self.contact_damping!r}: one "
                             f"of {CONTACT_DAMPINGS}")
        if not self.cutoff < self.activation_gap:
            raise ValueError(f"the activation gap {self.activation_gap:.3g} m is not above "
                             f"the cut-off eta R = {self.cutoff:.3g} m")

    def _check_neck(self) -> None:
        check_neck_band(self.neck_cells_per_radius, self.cells_per_diameter, self.eta,
                        self.unforced_wall_rows)

    @property
    def cells_per_diameter(self) -> float:
        return 2.0 * self.radius / self.spacing

    def resolved(self, s: float) -> float:
        """``r(s)`` of this correction's grid (square cells, or the neck band's table)."""
        if self.neck_cells_per_radius > 0.0:
            return neck_fraction_function(self.cells_per_diameter,
                                          float(self.neck_cells_per_radius))(s)
        return resolved_fraction(s, self.unforced_wall_rows)

    def contact_coefficient(self, delta_n: float) -> float:
        """The film's damping (N s/m^2) in contact at the actual gap ``h = eta R + delta_n``
        (``delta_n <= 0``; ``h`` floored at ``1e-3 eta R``), not saturated (``contact_damping
        = "gap"``)."""
        h = max(self.cutoff + min(delta_n, 0.0), 1e-3 * self.cutoff)
        f = FORCES["jeffrey-onishi"][0](h / self.radius)
        return self.mu * f * (1.0 - self.resolved(h / self.spacing))

    @property
    def cutoff(self) -> float:
        return self.eta * self.radius

    @property
    def activation_gap(self) -> float:
        return self.activation_cells * self.spacing

    def coefficient(self, gap: float) -> float:
        """``c(h)`` (N s/m^2): the correction's force is ``-c(h) V`` per unit length."""
        if gap >= self.activation_gap:
            return 0.0
        h = max(gap, self.cutoff)
        f = FORCES["jeffrey-onishi"][0](h / self.radius)
        return self.mu * f * (1.0 - self.resolved(h / self.spacing))

    def added_mass(self, gap: float) -> float:
        """The film's inertia the grid does not resolve (kg/m), added to the body's mass in
        the film's sub-steps: the wall's share of potential flow's added mass, ``(C(h_e/R)
        - 1) rho_f pi R^2`` (``theory.added_mass``: ``C -> 1`` far from the wall, 2.29 at
        contact), times the share ``1 - r(h_e/Delta)`` the grid does not resolve, as for
        the viscous force; zero at and above the activation gap, or when ``rho_f = 0``."""
        if self.rho_f == 0.0 or gap >= self.activation_gap:
            return 0.0
        h = max(gap, self.cutoff)
        wall = coefficient_at(h / self.radius) - 1.0
        unresolved = 1.0 - self.resolved(h / self.spacing)
        return self.rho_f * math.pi * self.radius * self.radius * wall * unresolved
