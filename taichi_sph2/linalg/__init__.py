"""Small dense linear algebra as unrolled ``@ti.func``s (Taichi's ``ti.solve`` stops at 3x3)."""
