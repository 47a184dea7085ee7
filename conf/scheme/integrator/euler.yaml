# First-order positions (every preset's default): x^{n+1} = x^n + dt u^{n+1}, the velocity
# computed on the layout of x^n (docs/isph.md §6).
