"""MuJoCo flex cloth: physical references of the reduced-order garments (see ``docs/cloth.md``)."""
