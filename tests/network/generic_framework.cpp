// Test-only ground truth: a generic periodic framework with exact arithmetic modulo a prime (see
// generic_framework.hpp).
#include "network/generic_framework.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace jamkit::test {
namespace {

constexpr std::uint64_t kP = (1ull << 31) - 1;  // a Mersenne prime: products fit in 64 bits, cheap reduction

std::uint64_t reduce(std::uint64_t x) {  // x < 2^62
  x = (x & kP) + (x >> 31);
  x = (x & kP) + (x >> 31);
  return x >= kP ? x - kP : x;
}
std::uint64_t add(std::uint64_t a, std::uint64_t b) { return a + b >= kP ? a + b - kP : a + b; }
std::uint64_t sub(std::uint64_t a, std::uint64_t b) { return a >= b ? a - b : a + kP - b; }
std::uint64_t mul(std::uint64_t a, std::uint64_t b) { return reduce(a * b); }
std::uint64_t power(std::uint64_t a, std::uint64_t e) {
  std::uint64_t r = 1;
  for (; e > 0; e >>= 1, a = mul(a, a))
    if (e & 1u) r = mul(r, a);
  return r;
}
std::uint64_t inverse(std::uint64_t a) { return power(a, kP - 2); }
std::uint64_t of_int(int v) {
  return v >= 0 ? static_cast<std::uint64_t>(v) % kP : kP - static_cast<std::uint64_t>(-static_cast<std::int64_t>(v)) % kP;
}

struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t element() { return next() % kP; }
};

int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

}  // namespace

GenericFramework::GenericFramework(int n_vertices, int k, int balanced_trivial, const std::vector<GainBond>& bonds,
                                   std::uint64_t seed)
    : n_(n_vertices), k_(k), bonds_(bonds) {
  if (n_vertices < 1 || (k != 2 && k != 3) || balanced_trivial < 2 || balanced_trivial > 3 || (k == 2 && balanced_trivial == 2))
    throw std::invalid_argument("GenericFramework: n >= 1, k = 2 or 3, 3 trivial motions for k = 2");
  Rng rng{seed * 0x2545F4914F6CDD1Dull + 7};
  for (auto& row : lx_)
    for (auto& v : row) v = rng.element();
  const auto n = static_cast<std::size_t>(n_);
  x_.resize(n), y_.resize(n);
  for (std::size_t i = 0; i < n; ++i) x_[i] = rng.element(), y_[i] = rng.element();
  const std::size_t cols = n * static_cast<std::size_t>(k_);
  std::vector<Vec> rows;
  for (const GainBond& b : bonds_) {
    if (b.a == b.b) continue;
    if (b.a < 0 || b.b < 0 || b.a >= n_ || b.b >= n_) throw std::out_of_range("GenericFramework: vertex out of range");
    const std::uint64_t gx = of_int(b.gx), gy = of_int(b.gy);
    const std::uint64_t lgx = add(mul(lx_[0][0], gx), mul(lx_[0][1], gy));
    const std::uint64_t lgy = add(mul(lx_[1][0], gx), mul(lx_[1][1], gy));
    const auto ua = static_cast<std::size_t>(b.a), ub = static_cast<std::size_t>(b.b);
    Vec r(cols, 0);
    const auto at = [&](std::size_t v, std::size_t c) -> std::uint64_t& { return r[v * static_cast<std::size_t>(k_) + c]; };
    if (k_ == 2) {
      const std::uint64_t dx = sub(add(x_[ub], lgx), x_[ua]), dy = sub(add(y_[ub], lgy), y_[ua]);
      at(ua, 0) = sub(at(ua, 0), dx), at(ua, 1) = sub(at(ua, 1), dy);
      at(ub, 0) = add(at(ub, 0), dx), at(ub, 1) = add(at(ub, 1), dy);
    } else {
      const std::uint64_t nx = rng.element(), ny = rng.element(), px = rng.element(), py = rng.element();
      // n . J X = -n_x X_y + n_y X_x
      const auto ndotj = [&](std::uint64_t X, std::uint64_t Y) { return sub(mul(ny, X), mul(nx, Y)); };
      at(ua, 0) = sub(at(ua, 0), nx), at(ua, 1) = sub(at(ua, 1), ny);
      at(ub, 0) = add(at(ub, 0), nx), at(ub, 1) = add(at(ub, 1), ny);
      at(ua, 2) = sub(at(ua, 2), ndotj(px, py));
      at(ub, 2) = add(at(ub, 2), ndotj(sub(px, lgx), sub(py, lgy)));
      if (balanced_trivial == 2) at(ub, 2) = add(at(ub, 2), rng.element());
    }
    rows.push_back(std::move(r));
  }
  // Reduced row echelon form, then the null space.
  std::vector<int> pivot_col;
  std::size_t top = 0;
  for (std::size_t c = 0; c < cols && top < rows.size(); ++c) {
    std::size_t p = top;
    while (p < rows.size() && rows[p][c] == 0) ++p;
    if (p == rows.size()) continue;
    std::swap(rows[p], rows[top]);
    const std::uint64_t inv = inverse(rows[top][c]);
    for (auto& v : rows[top]) v = mul(v, inv);
    for (std::size_t q = 0; q < rows.size(); ++q) {
      if (q == top || rows[q][c] == 0) continue;
      const std::uint64_t f = rows[q][c];
      for (std::size_t j = c; j < cols; ++j) rows[q][j] = sub(rows[q][j], mul(f, rows[top][j]));
    }
    pivot_col.push_back(static_cast<int>(c));
    ++top;
  }
  rank_ = static_cast<int>(top);
  std::vector<char> is_pivot(cols, 0);
  for (int c : pivot_col) is_pivot[static_cast<std::size_t>(c)] = 1;
  for (std::size_t f = 0; f < cols; ++f) {
    if (is_pivot[f]) continue;
    Vec m(cols, 0);
    m[f] = 1;
    for (std::size_t q = 0; q < top; ++q) m[static_cast<std::size_t>(pivot_col[q])] = sub(0, rows[q][f]);
    kernel_.push_back(std::move(m));
  }
  // The basis vectors are local (most vertices still in most of them), so the tests use three
  // random combinations instead: a relative motion that some motion has survives all three
  // with probability p^-3.
  motions_ = static_cast<int>(kernel_.size());
  std::vector<Vec> mixed;
  for (int t = 0; t < 3 && !kernel_.empty(); ++t) {
    Vec m(cols, 0);
    for (const Vec& b : kernel_) {
      const std::uint64_t c = rng.element();
      for (std::size_t j = 0; j < cols; ++j) m[j] = add(m[j], mul(c, b[j]));
    }
    mixed.push_back(std::move(m));
  }
  kernel_ = std::move(mixed);
}

bool GenericFramework::rigid(int a, int b, int gx, int gy) const {
  const std::uint64_t hx = of_int(gx), hy = of_int(gy);
  const std::uint64_t lgx = add(mul(lx_[0][0], hx), mul(lx_[0][1], hy));
  const std::uint64_t lgy = add(mul(lx_[1][0], hx), mul(lx_[1][1], hy));
  const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
  for (const Vec& m : kernel_) {
    if (k_ == 2) {
      const std::uint64_t dx = sub(add(x_[ub], lgx), x_[ua]), dy = sub(add(y_[ub], lgy), y_[ua]);
      const std::uint64_t rel = add(mul(dx, sub(velocity(m, b, 0), velocity(m, a, 0))),
                                    mul(dy, sub(velocity(m, b, 1), velocity(m, a, 1))));
      if (rel != 0) return false;
    } else {
      // Body b's image at L g moves as u_b + w_b J (X - L g); the same field as a's iff
      // w_b = w_a and u_b - w_b J L g = u_a (J (x, y) = (-y, x)).
      const std::uint64_t wa = velocity(m, a, 2), wb = velocity(m, b, 2);
      if (wa != wb) return false;
      const std::uint64_t jx = sub(0, lgy), jy = lgx;
      if (sub(velocity(m, b, 0), mul(wb, jx)) != velocity(m, a, 0)) return false;
      if (sub(velocity(m, b, 1), mul(wb, jy)) != velocity(m, a, 1)) return false;
    }
  }
  return true;
}

std::vector<std::int64_t> GenericFramework::clusters(int range) const {
  const std::size_t nb = bonds_.size();
  std::vector<std::int64_t> label(nb, -1);
  std::map<std::tuple<int, int, int>, std::int64_t> ids;  // key of a cluster -> id
  const auto id_of = [&](std::tuple<int, int, int> key) {
    const auto it = ids.find(key);
    if (it != ids.end()) return it->second;
    const auto id = static_cast<std::int64_t>(ids.size());
    ids.emplace(key, id);
    return id;
  };
  if (k_ == 3) {
    // Bodies partition the vertices: a vertex joins another's body when some shift makes them one.
    std::vector<int> parent(static_cast<std::size_t>(n_));
    std::iota(parent.begin(), parent.end(), 0);
    for (int a = 0; a < n_; ++a)
      for (int b = a + 1; b < n_; ++b) {
        if (find(parent, a) == find(parent, b)) continue;
        bool turns_alike = true;  // rigid() for every shift needs w_a = w_b in every motion
        for (const Vec& m : kernel_) turns_alike = turns_alike && velocity(m, a, 2) == velocity(m, b, 2);
        if (!turns_alike) continue;
        bool one = false;
        for (int hx = -range; hx <= range && !one; ++hx)
          for (int hy = -range; hy <= range && !one; ++hy) one = rigid(a, b, hx, hy);
        if (one) parent[static_cast<std::size_t>(find(parent, b))] = find(parent, a);
      }
    for (std::size_t e = 0; e < nb; ++e) {
      const GainBond& b = bonds_[e];
      if (b.a == b.b) continue;
      const int ra = find(parent, b.a), rb = find(parent, b.b);
      label[e] = ra == rb ? id_of({0, ra, 0}) : id_of({1, std::min(b.a, b.b), std::max(b.a, b.b)});
    }
    return label;
  }
  // k = 2: the body of bond e = (a, b, g) holds the lifted vertices (w, h) rigid with a and with
  // b's image at g; a bond (c, d, g') lies in it when c at some h and d at h + g' are in it.
  std::vector<int> parent(nb);
  std::iota(parent.begin(), parent.end(), 0);
  const int side = 2 * range + 1;
  const auto un = static_cast<std::size_t>(n_), cells = static_cast<std::size_t>(side * side);
  // bar[(a n + w) cells + shift]: the bar from a to w's image is in the closure.
  std::vector<char> bar(un * un * cells, 0), in(un * cells, 0);
  const auto shift_index = [&](int hx, int hy) { return static_cast<std::size_t>((hx + range) * side + hy + range); };
  // rigid() for every shift at once: (x_w + L h - x_a) . (u_w - u_a) = A + h_x B_x + h_y B_y.
  for (int a = 0; a < n_; ++a)
    for (int w = 0; w < n_; ++w) {
      char* alive = &bar[(static_cast<std::size_t>(a) * un + static_cast<std::size_t>(w)) * cells];
      std::fill(alive, alive + cells, 1);
      const auto ua = static_cast<std::size_t>(a), uw = static_cast<std::size_t>(w);
      std::size_t left = cells;
      for (std::size_t q = 0; q < kernel_.size() && left > 0; ++q) {
        const Vec& m = kernel_[q];
        const std::uint64_t dux = sub(velocity(m, w, 0), velocity(m, a, 0)), duy = sub(velocity(m, w, 1), velocity(m, a, 1));
        const std::uint64_t A = add(mul(sub(x_[uw], x_[ua]), dux), mul(sub(y_[uw], y_[ua]), duy));
        const std::uint64_t Bx = add(mul(lx_[0][0], dux), mul(lx_[1][0], duy)), By = add(mul(lx_[0][1], dux), mul(lx_[1][1], duy));
        for (int hx = -range; hx <= range; ++hx)
          for (int hy = -range; hy <= range; ++hy) {
            char& c = alive[shift_index(hx, hy)];
            if (c && add(A, add(mul(of_int(hx), Bx), mul(of_int(hy), By))) != 0) c = 0, --left;
          }
      }
    }
  const auto rigid_at = [&](int a, int w, int hx, int hy) {
    if (hx < -range || hx > range || hy < -range || hy > range) return false;
    return bar[(static_cast<std::size_t>(a) * un + static_cast<std::size_t>(w)) * cells + shift_index(hx, hy)] != 0;
  };
  std::vector<std::vector<std::array<int, 2>>> shifts(un);  // per vertex: its shifts in the body
  for (std::size_t e = 0; e < nb; ++e) {
    const GainBond& b = bonds_[e];
    if (b.a == b.b) continue;
    for (int w = 0; w < n_; ++w) {
      auto& sw = shifts[static_cast<std::size_t>(w)];
      sw.clear();
      for (int hx = -range; hx <= range; ++hx)
        for (int hy = -range; hy <= range; ++hy) {
          const bool holds = rigid_at(b.a, w, hx, hy) && rigid_at(b.b, w, hx - b.gx, hy - b.gy);
          in[static_cast<std::size_t>(w) * cells + shift_index(hx, hy)] = holds ? 1 : 0;
          if (holds) sw.push_back({hx, hy});
        }
    }
    for (std::size_t f = 0; f < nb; ++f) {
      const GainBond& c = bonds_[f];
      if (c.a == c.b || f == e) continue;
      bool holds = false;
      for (const auto& h : shifts[static_cast<std::size_t>(c.a)]) {
        const int tx = h[0] + c.gx, ty = h[1] + c.gy;
        if (tx < -range || tx > range || ty < -range || ty > range) continue;
        if (in[static_cast<std::size_t>(c.b) * cells + shift_index(tx, ty)]) holds = true;
      }
      if (holds) parent[static_cast<std::size_t>(find(parent, static_cast<int>(f)))] = find(parent, static_cast<int>(e));
    }
  }
  for (std::size_t e = 0; e < nb; ++e)
    if (bonds_[e].a != bonds_[e].b) label[e] = id_of({0, find(parent, static_cast<int>(e)), 0});
  return label;
}

}  // namespace jamkit::test
