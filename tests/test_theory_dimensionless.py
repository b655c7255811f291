"""The seed's dimensionless groups (theory.dimensionless): St, Re, rho*, m*."""

import pytest

from theory import dimensionless


def test_dimensionless_groups():
    rho_p, rho_f, D, v, mu = 8000.0, 1000.0, 2e-3, 0.3, 1e-3
    St = dimensionless.stokes_number(rho_p, rho_f, D, v, mu)
    Re = dimensionless.reynolds_number(rho_f, D, v, mu)
    assert St == pytest.approx(9000 * 2e-3 * 0.3 / 9e-3, rel=1e-14)
    assert Re == pytest.approx(600.0, rel=1e-14)
    # eq. St: St = (1/9)(1 + C_M rho_f/rho_p)(rho_p/rho_f) Re; equal to Re at ratio 8, C_M = 1
    assert St == pytest.approx((1 + rho_f / rho_p) * (rho_p / rho_f) * Re / 9, rel=1e-14)
    assert St == pytest.approx(Re, rel=1e-14)
    assert dimensionless.stokes_number(rho_p, rho_f, D, v, mu, C_M=0.0) == pytest.approx(
        8 / 9 * Re)
