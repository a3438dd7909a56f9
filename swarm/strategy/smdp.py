"""SMDP statistics on the abstract regions (§5.3, Eq. 5.15-5.20, 5.23).

Per transition (s, a, s') we keep the count n(s, a, s'), the sum of e^{-beta d}, the accumulated
transition reward sigma_r and the accumulated reward rates sigma_rho, and the number of failed
transitions; per (s, a) the totals n(s, a) and failures. From them:

- P(s'|s, a) = n(s, a, s') / n(s, a),
- gamma-hat(s, a, s') = mean of e^{-beta d}: Eq. 5.19 is the incremental form of this mean, we
  keep the sum so that a transition leaving the horizon (§5.5.5) is removed exactly
  (`gamma_running_average` is Eq. 5.19 itself, for the record and the tests),
- lambda(s, a, s') = (1 - gamma)/beta, Eq. 5.18,
- R-hat(s, a), the expected discounted reward of one transition (see below),
- Q(s, a) = R-hat(s, a) + sum_s' P(s'|s, a) gamma(s, a, s') V(s'), the inner term of Eq. 5.15,
- Q(s, a, s') = R-hat(s, a, s') + gamma V(s'), Eq. 5.23, with sum_s' P Q(s, a, s') = Q(s, a).

R-hat (`reward_estimate`). Eq. 5.14 defines the value by the expectation of each transition's
own discounted reward, e^{-beta t} r + integral of e^{-beta t} rho. Eq. 5.17/5.20 (Kochenderfer's
estimator) factor it per successor into the mean discount times the mean reward,
gamma-hat(s, a, s') (sigma_r - sigma_rho / beta) + sigma_rho / beta. The two agree when a
transition's duration and its reward are independent given (s, a, s'); they are not while a
region still mixes states the heuristics have not told apart: in one region holding an object
and not, "approach the black base" is a 30-s carry that pays 10,000 or a 2-s failure at the base
that pays nothing, both back into the same region, and the factored form pays the carry's reward
at the failure's discount. Measured (ch8 alone, seed 2, robot r2 after 1,200 s, one region):
R-hat = 1,107 factored against 140 as the mean of the transitions' own discounted rewards, so
V = 1,989 against 251; the inflated V_max hid the spread of the greedy traces from the transition
heuristic (QVar 0.14 < theta_TV = 0.2 against 0.95) and the region was never split. By default
("sample") R-hat is the mean of the transitions' own e^{-beta d} r + (1 - e^{-beta d}) rho / beta
(per successor for Eq. 5.23): the same quantity as Eq. 5.14, estimated without the independence
assumption; "factored" is Eq. 5.20 as printed.

Note P(s'|s,a) gamma-hat(s,a,s') = sum(e^{-beta d}) / n(s, a), so a backup needs no division per
successor. Predecessors (s, a) of every s' are tracked for prioritized sweeping.

Rebuilding after a split/merge (§5.5): `drop_regions` forgets every statistic with its source or
successor in the old regions; the caller re-adds the transitions of the rows of the new regions
(and of the rows leading into them) with `add_many`, which aggregates with numpy. The cost is
proportional to the experience of the affected regions, not to the whole model.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

# fields of a transition statistic: count, sum of e^{-beta d}, sums of r and rho, failures, and
# the sum of the transitions' own discounted rewards e^{-beta d} r + (1 - e^{-beta d}) rho / beta
N, GSUM, SR, SRHO, NFAIL, SDR = range(6)
REWARD_ESTIMATES = ("sample", "factored")


def gamma_running_average(gamma: float, n: int, duration: float, beta: float) -> float:
    """gamma-hat after the n-th transition of duration d, Eq. 5.19."""
    return gamma + (np.exp(-beta * duration) - gamma) / n


class SmdpModel:
    """Counts and sums per (s, a, s') with the estimators of Eq. 5.17-5.20."""

    def __init__(self, beta: float, reward_estimate: str = "sample") -> None:
        if reward_estimate not in REWARD_ESTIMATES:
            raise ValueError(f"reward_estimate {reward_estimate!r}: use one of {REWARD_ESTIMATES}")
        self.beta = float(beta)
        self.sampled = reward_estimate == "sample"
        self._out: dict[tuple[int, int], dict[int, list[float]]] = {}
        self._sa: dict[tuple[int, int], list[int]] = {}  # (s, a) -> [n, failures]
        self._pred: dict[int, set[tuple[int, int]]] = {}
        self._actions: dict[int, set[int]] = {}
        self._n_s: dict[int, int] = {}
        self.n_transitions = 0
        self._pw: dict[int, list[tuple[int, float]]] = {}
        """`predecessor_weights` per successor, dropped whenever a weight it holds can change."""
        self._sorted_actions: dict[int, tuple[int, ...]] = {}
        """`actions` per region, dropped when the region's action set changes."""

    # -- updates ------------------------------------------------------------------------------
    def add(self, s: int, a: int, s2: int, duration: float, reward: float, reward_rate: float,
            failed: bool) -> None:
        """Count one transition s --a--> s' that took `duration` and earned (r, rho)."""
        g = float(np.exp(-self.beta * duration))
        self._add(s, a, s2, 1, g, reward, reward_rate, int(failed), self._discounted(g, reward, reward_rate))

    def remove(self, s: int, a: int, s2: int, duration: float, reward: float, reward_rate: float,
               failed: bool) -> None:
        """Forget one transition counted by `add` (horizon, §5.5.5)."""
        g = float(np.exp(-self.beta * duration))
        self._add(s, a, s2, -1, -g, -reward, -reward_rate, -int(failed),
                  -self._discounted(g, reward, reward_rate))

    def _discounted(self, g, reward, reward_rate):
        """A transition's own discounted reward, e^{-beta d} r + (1 - e^{-beta d}) rho / beta."""
        return g * reward + (1.0 - g) * reward_rate / self.beta

    def add_many(self, s: np.ndarray, a: np.ndarray, s2: np.ndarray, durations: np.ndarray,
                 rewards: np.ndarray, reward_rates: np.ndarray, failures: np.ndarray) -> None:
        """Count many transitions at once (rebuild after split/merge, checkpoint restore)."""
        if not len(s):
            return
        keys = np.stack([np.asarray(s), np.asarray(a), np.asarray(s2)], axis=1).astype(np.int64)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        m = len(uniq)
        cnt = np.bincount(inv, minlength=m)
        g_each = np.exp(-self.beta * np.asarray(durations, dtype=float))
        r_each = np.asarray(rewards, dtype=float)
        rho_each = np.asarray(reward_rates, dtype=float)
        gs = np.bincount(inv, g_each, m)
        sr = np.bincount(inv, r_each, m)
        srho = np.bincount(inv, rho_each, m)
        nf = np.bincount(inv, np.asarray(failures, dtype=float), m)
        sdr = np.bincount(inv, self._discounted(g_each, r_each, rho_each), m)
        for (si, ai, s2i), c, g, r, rho, f, dr in zip(uniq.tolist(), cnt.tolist(), gs.tolist(),
                                                       sr.tolist(), srho.tolist(), nf.tolist(),
                                                       sdr.tolist()):
            self._add(si, ai, s2i, c, g, r, rho, int(round(f)), dr)

    def _add(self, s: int, a: int, s2: int, n: int, g: float, r: float, rho: float, f: int,
             dr: float) -> None:
        key = (s, a)
        succ = self._out.get(key)
        if succ is None:
            succ = self._out[key] = {}
            self._sa[key] = [0, 0]
            self._actions.setdefault(s, set()).add(a)
            self._sorted_actions.pop(s, None)
        # n(s, a) changes, so does every weight P(s'|s, a) gamma(s, a, s') of this pair
        pw = self._pw
        for t in succ:
            pw.pop(t, None)
        pw.pop(s2, None)
        st = succ.get(s2)
        if st is None:
            st = succ[s2] = [0, 0.0, 0.0, 0.0, 0, 0.0]
            self._pred.setdefault(s2, set()).add(key)
        st[N] += n
        st[GSUM] += g
        st[SR] += r
        st[SRHO] += rho
        st[NFAIL] += f
        st[SDR] += dr
        sa = self._sa[key]
        sa[0] += n
        sa[1] += f
        self._n_s[s] = self._n_s.get(s, 0) + n
        self.n_transitions += n
        if st[N] <= 0:
            del succ[s2]
            self._drop_pred(s2, key)
        if sa[0] <= 0:
            self._forget_sa(key)
        if self._n_s[s] <= 0:
            del self._n_s[s]

    def _drop_pred(self, s2: int, key: tuple[int, int]) -> None:
        preds = self._pred.get(s2)
        if preds is not None:
            preds.discard(key)
            if not preds:
                del self._pred[s2]

    def _forget_sa(self, key: tuple[int, int]) -> None:
        for s2 in self._out.pop(key, {}):
            self._drop_pred(s2, key)
            self._pw.pop(s2, None)
        del self._sa[key]
        self._sorted_actions.pop(key[0], None)
        acts = self._actions[key[0]]
        acts.discard(key[1])
        if not acts:
            del self._actions[key[0]]

    def drop_regions(self, regions: Iterable[int]) -> set[int]:
        """Forget every statistic whose source or successor is one of `regions`.

        Returns the other regions whose statistics changed (predecessors of the dropped ones)."""
        regions = set(regions)
        self._pw.clear()
        self._sorted_actions.clear()
        for s in regions:
            for a in list(self._actions.get(s, ())):
                n, _ = self._sa[(s, a)]
                self.n_transitions -= n
                self._forget_sa((s, a))
            self._n_s.pop(s, None)
        touched: set[int] = set()
        for s2 in regions:
            for key in list(self._pred.get(s2, ())):
                st = self._out[key].pop(s2)
                self._drop_pred(s2, key)
                sa = self._sa[key]
                sa[0] -= st[N]
                sa[1] -= st[NFAIL]
                self._n_s[key[0]] -= st[N]
                self.n_transitions -= st[N]
                touched.add(key[0])
                if sa[0] <= 0:
                    self._forget_sa(key)
                if self._n_s[key[0]] <= 0:
                    del self._n_s[key[0]]
        return touched - regions

    # -- structure ----------------------------------------------------------------------------
    def actions(self, s: int) -> list[int]:
        """Actions tried in s, ascending."""
        return list(self.sorted_actions(s))

    def sorted_actions(self, s: int) -> tuple[int, ...]:
        """`actions` as a tuple, kept between changes of the region's action set (the hot path)."""
        acts = self._sorted_actions.get(s)
        if acts is None:
            acts = self._sorted_actions[s] = tuple(sorted(self._actions.get(s, ())))
        return acts

    def successors(self, s: int, a: int) -> list[int]:
        """succ_a(s) = {s' | P(s'|s, a) > 0} (§5.5.1), ascending."""
        return sorted(self._out.get((s, a), ()))

    def predecessors(self, s2: int) -> list[tuple[int, int]]:
        """The (s, a) pairs that led to s' at least once."""
        return sorted(self._pred.get(s2, ()))

    def regions(self) -> set[int]:
        """Regions that occur in any statistic, as source or successor."""
        return set(self._actions) | set(self._pred)

    # -- estimators ---------------------------------------------------------------------------
    def n(self, s: int, a: int, s2: int) -> int:
        """n(s, a, s')."""
        st = self._out.get((s, a), {}).get(s2)
        return int(st[N]) if st else 0

    def n_sa(self, s: int, a: int) -> int:
        """n(s, a)."""
        sa = self._sa.get((s, a))
        return int(sa[0]) if sa else 0

    def n_s(self, s: int) -> int:
        """Transitions recorded from s, any action (the visit count of s)."""
        return self._n_s.get(s, 0)

    def p(self, s2: int, s: int, a: int) -> float:
        """P(s'|s, a) = n(s, a, s') / n(s, a)."""
        n = self.n_sa(s, a)
        return self.n(s, a, s2) / n if n else 0.0

    def gamma_hat(self, s: int, a: int, s2: int) -> float:
        """gamma-hat(s, a, s'): mean e^{-beta d} of the transitions, Eq. 5.19."""
        st = self._out[(s, a)][s2]
        return st[GSUM] / st[N]

    def lam(self, s: int, a: int, s2: int) -> float:
        """lambda(s, a, s') = (1 - gamma(s, a, s')) / beta, Eq. 5.18."""
        return (1.0 - self.gamma_hat(s, a, s2)) / self.beta

    def mean_reward(self, s: int, a: int, s2: int) -> tuple[float, float]:
        """(r(s, a, s'), rho(s, a, s')) = (sigma_r, sigma_rho) / n(s, a, s')."""
        st = self._out[(s, a)][s2]
        return st[SR] / st[N], st[SRHO] / st[N]

    def sigma(self, s: int, a: int, s2: int) -> tuple[float, float]:
        """(sigma_r, sigma_rho)(s, a, s'): accumulated transition rewards and reward rates."""
        st = self._out[(s, a)][s2]
        return st[SR], st[SRHO]

    def failure_rate(self, s: int, a: int) -> float:
        """f = |failure traces| / |all traces| of a in s (§5.5.2, Fig. 5.4); 0 if never tried."""
        sa = self._sa.get((s, a))
        return sa[1] / sa[0] if sa else 0.0

    def reward_hat(self, s: int, a: int) -> float:
        """Estimated reward R-hat(s, a): the mean discounted reward of the transitions, or Eq.
        5.20 (`reward_estimate = "factored"`)."""
        if self.sampled:
            return sum(st[SDR] for st in self._out[(s, a)].values()) / self._sa[(s, a)][0]
        b = self.beta
        total = 0.0
        for st in self._out[(s, a)].values():
            g = st[GSUM] / st[N]
            total += g * (st[SR] - st[SRHO] / b) + st[SRHO] / b
        return total / self._sa[(s, a)][0]

    def reward_expected(self, s: int, a: int) -> float:
        """R(s, a) = sum_s' P(s'|s,a) (gamma r + lambda rho), Eq. 5.17, with Eq. 5.18."""
        total = 0.0
        for s2 in self._out[(s, a)]:
            r, rho = self.mean_reward(s, a, s2)
            total += self.p(s2, s, a) * (self.gamma_hat(s, a, s2) * r + self.lam(s, a, s2) * rho)
        return total

    def q_value(self, s: int, a: int, values: Mapping[int, float], default: float = 0.0) -> float:
        """Q(s, a) = R-hat(s, a) + sum_s' P(s'|s, a) gamma(s, a, s') V(s') (Eq. 5.15, 5.20)."""
        if self.sampled:  # a plain loop: the hot path of sweeping, summed in the same order
            total = 0.0
            get = values.get
            for s2, (_, g, _, _, _, dr) in self._out[(s, a)].items():  # [N, GSUM, .., SDR]
                total += dr + g * get(s2, default)
            return total / self._sa[(s, a)][0]
        b = self.beta
        total = 0.0
        for s2, st in self._out[(s, a)].items():
            g = st[GSUM] / st[N]
            total += g * st[SR] + (1.0 - g) * st[SRHO] / b + st[GSUM] * values.get(s2, default)
        return total / self._sa[(s, a)][0]

    def q_transition(self, s: int, a: int, s2: int, values: Mapping[int, float],
                     default: float = 0.0) -> float:
        """Q(s, a, s') = R-hat(s, a, s') + gamma V(s') (Eq. 5.23: gamma (r + V(s')) + lambda rho
        when factored)."""
        if self.sampled:
            st = self._out[(s, a)][s2]
            return (st[SDR] + st[GSUM] * values.get(s2, default)) / st[N]
        r, rho = self.mean_reward(s, a, s2)
        g = self.gamma_hat(s, a, s2)
        return g * (r + values.get(s2, default)) + (1.0 - g) / self.beta * rho

    def tried_q(self, s: int, values: Mapping[int, float], default: float,
                n_actions: int) -> dict[int, float]:
        """{a: Q(s, a)} of the actions tried in s below `n_actions`, ascending (`q_value` each)."""
        return {a: self.q_value(s, a, values, default)
                for a in self.sorted_actions(s) if a < n_actions}

    def predecessor_weights(self, s2: int) -> list[tuple[int, float]]:
        """(s, `backup_weight(s, a, s')`) of every pair (s, a) that led to s', in ascending (s, a)."""
        pw = self._pw.get(s2)
        if pw is None:
            out, sa = self._out, self._sa
            pw = self._pw[s2] = [(key[0], out[key][s2][GSUM] / sa[key][0])
                                 for key in sorted(self._pred.get(s2, ()))]
        return pw

    def backup_weight(self, s: int, a: int, s2: int) -> float:
        """P(s'|s, a) gamma(s, a, s'): how much a change of V(s') moves Q(s, a)."""
        return self._out[(s, a)][s2][GSUM] / self._sa[(s, a)][0]
