"""Exact evaluation of a whole population on an environment whose transition table is known.

Gymnasium's toy-text environments (FrozenLake, CliffWalking, Taxi) publish their dynamics:
``env.unwrapped.P[state][action]`` is a list of ``(probability, next state, reward,
terminated)`` and ``initial_state_distrib`` the start distribution. A table is a
deterministic policy, so its episode's distribution is known exactly: :meth:`KnownMDP.play`
pushes the start distribution through the policy's transitions for the step cap's number of
steps, for every table of the population at once (one ``numpy.bincount`` a step), and gives
each table's

- expected return, expected steps, probability of ending at the goal (terminated with a
  positive last reward) and of terminating at all;
- expected visits of each state, from which the entries the episodes may use follow.

On a deterministic environment with one start (FrozenLake with ``is_slippery=False``,
CliffWalking) that is the one episode the reference path plays; on a slippery one, or on
Taxi's 300 starts, it is the mean over infinitely many episodes, computed: no sampling noise,
and nothing to confirm on held-out seeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Families whose ``unwrapped.P`` and ``initial_state_distrib`` the exact path reads.
KNOWN_MDP_FAMILIES = ("FrozenLake", "FrozenLake8x8", "CliffWalking", "CliffWalkingSlippery", "Taxi")
#: Mass below this is treated as gone (every path ended): the loop stops early.
NEGLIGIBLE = 1e-12


def has_transition_table(unwrapped: Any) -> bool:
    """Does the environment publish its dynamics as toy-text's ``P`` and ``initial_state_distrib``?"""
    P = getattr(unwrapped, "P", None)
    start = getattr(unwrapped, "initial_state_distrib", None)
    return isinstance(P, dict) and len(P) > 0 and start is not None and len(start) == len(P)


class KnownMDP:
    """The transition table as arrays: (states, actions, outcomes) of next state, probability, reward and
    terminated, padded with probability 0; ``horizon`` is the bridge's step cap."""

    def __init__(self, unwrapped: Any, horizon: int) -> None:
        P = unwrapped.P
        states = len(P)
        actions = len(P[0])
        outcomes = max(len(P[s][a]) for s in range(states) for a in range(actions))
        self.states, self.actions, self.outcomes, self.horizon = states, actions, outcomes, int(horizon)
        shape = (states, actions, outcomes)
        self.next = np.zeros(shape, np.int64)
        self.probability = np.zeros(shape, np.float64)
        self.reward = np.zeros(shape, np.float64)
        self.terminal = np.zeros(shape, bool)
        for s in range(states):
            for a in range(actions):
                for k, (p, s2, r, done) in enumerate(P[s][a]):
                    self.next[s, a, k], self.probability[s, a, k] = s2, p
                    self.reward[s, a, k], self.terminal[s, a, k] = r, done
        self.start = np.asarray(unwrapped.initial_state_distrib, dtype=np.float64)
        #: every move certain (one outcome of probability 1): each start walks one path
        self.moves_deterministic = bool(np.all(self.probability.max(axis=2) == 1.0))
        first = np.argmax(self.probability, axis=2)[:, :, None]  # the one outcome of each (state, action)
        self._certain = (np.take_along_axis(self.next, first, axis=2)[:, :, 0],
                         np.take_along_axis(self.terminal, first, axis=2)[:, :, 0])
        self._certain_reward = np.take_along_axis(self.reward, first, axis=2)[:, :, 0]
        self.deterministic = bool(np.all((self.probability == 1.0) | (self.probability == 0.0))
                                  and np.count_nonzero(self.start) == 1)

    def play(self, policies: np.ndarray) -> dict[str, np.ndarray]:
        """Each policy's episode distribution (policies: (N, states) action indices): ``reward`` (expected
        return), ``steps`` (expected length), ``goal`` (probability of terminating with a positive
        reward), ``terminated`` (of terminating at all) and ``reached`` ((N, states): visited with a
        positive probability); ``visits`` ((N, states) expected visits) where they are counted, and
        ``values`` (:meth:`values`) where they come for free.

        Deterministic moves from one start (CliffWalking, a lake that is not slippery) follow one walker
        per table; otherwise (Taxi's 300 starts, a slippery lake) the state distribution is pushed a step
        at a time, which costs the same for any number of starts."""
        if self.moves_deterministic and np.count_nonzero(self.start) == 1:
            visits = self._walk(policies)
        elif self.moves_deterministic:
            return self._doubled(policies)
        else:
            visits = self._spread(policies)
        rows = np.arange(self.states)[None, :]
        probability = self.probability[rows, policies]
        reward = self.reward[rows, policies]
        terminal = self.terminal[rows, policies]
        # every expectation is the visits times what one step from that state gives
        return {"reward": np.einsum("ns,ns->n", visits, np.einsum("nsk,nsk->ns", probability, reward)),
                "steps": visits.sum(axis=1),
                "goal": np.einsum("ns,ns->n", visits, (probability * (terminal & (reward > 0))).sum(axis=2)),
                "terminated": np.einsum("ns,ns->n", visits, (probability * terminal).sum(axis=2)),
                "visits": visits, "reached": visits > 0}

    def _steps(self, policies: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where every move is certain: each policy's next state from each state, ``states`` (a sink where an
        ended path stays) where the move ends the episode, (N, states + 1); and the reward and the goal (an
        ending with a positive reward) and whether it ends the episode, (N, states + 1), 0 at the sink."""
        count, states = policies.shape
        rows = np.arange(states)[None, :]
        nxt, ends = self._certain
        reward = self._certain_reward[rows, policies]
        ended = ends[rows, policies]
        sink = np.full((count, 1), states)
        jump = np.concatenate([np.where(ended, states, nxt[rows, policies]), sink], axis=1)
        pad = lambda a: np.concatenate([a.astype(np.float64), np.zeros((count, 1))], axis=1)  # noqa: E731
        return jump, pad(reward), pad(ended & (reward > 0)), pad(ended)

    def _summed(self, jump: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """(G, N, states + 1): each gain summed along each state's path for the cap's number of steps, by
        doubling (a path of 2h steps is two of h): log2(cap) rounds of (N, states) gathers."""
        count, width = jump.shape
        jump = (jump + (np.arange(count) * width)[:, None]).ravel()  # flat indices into (N * (states + 1))
        gains = gains.reshape(len(gains), -1)
        total = np.zeros_like(gains)
        position = np.arange(count * width)
        left = self.horizon
        while left:
            if left & 1:  # the path so far, extended by a stretch of the current length
                total += np.take(gains, position, axis=1)
                position = jump[position]
            left >>= 1
            if left:
                gains = gains + np.take(gains, jump, axis=1)
                jump = jump[jump]
        return total.reshape(len(total), count, width)

    def _doubled(self, policies: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`play` where every move is certain and there are many starts (Taxi's 300): the return, length,
        goal and ending of each state's path summed by doubling, weighted by the start distribution; the
        states reached walked from every start at once until every walker is where one has been before
        (from there on every path is one already walked), a few dozen steps rather than the cap's."""
        count, states = policies.shape
        jump, reward, goal, ended = self._steps(policies)
        alive = np.ones_like(reward)
        alive[:, states] = 0.0
        reward_sum, steps, goal_sum, ended_sum = self._summed(jump, np.stack([reward, alive, goal, ended]))
        start = np.concatenate([self.start, [0.0]])
        reached = np.zeros((count, states + 1), dtype=bool)
        table = np.arange(count)[:, None]
        position = np.broadcast_to(np.flatnonzero(self.start), (count, np.count_nonzero(self.start))).copy()
        for _ in range(self.horizon):
            reached[table, position] = True
            position = jump[table, position]
            if reached[table, position].all():
                break
        return {"reward": reward_sum @ start, "steps": steps @ start, "goal": goal_sum @ start,
                "terminated": ended_sum @ start, "reached": reached[:, :states], "values": reward_sum[:, :states]}

    def values(self, policies: np.ndarray) -> np.ndarray:
        """(N, states): each policy's expected return over the step cap's number of steps from each state, the
        start or not (``values @ start`` is :meth:`play`'s ``reward``). It is the credit of each of the table's
        entries (the credit engine's policy switching compares it between tables, state by state).

        Deterministic moves: the sum of the rewards along each state's path, by doubling (a path of 2h steps
        is two of h), in log2(cap) steps of (N, states) gathers; otherwise the cap's backups
        V <- sum_k p (r + (1 - terminal) V(next))."""
        count, states = policies.shape
        rows = np.arange(states)[None, :]
        if self.moves_deterministic:
            jump, reward, _, _ = self._steps(policies)
            return self._summed(jump, reward[None])[0, :, :states]
        probability = self.probability[rows, policies]  # (N, S, K)
        step = np.einsum("nsk,nsk->ns", probability, self.reward[rows, policies])
        going = probability * ~self.terminal[rows, policies]
        index = self.next[rows, policies]
        table = np.arange(count)[:, None, None]
        value = np.zeros((count, states))
        for _ in range(self.horizon):
            value = step + np.einsum("nsk,nsk->ns", going, value[table, index])
        return value

    def _walk(self, policies: np.ndarray) -> np.ndarray:
        """Expected visits where every move is certain and the start is one state: one walker per table, its
        positions recorded step by step (a few numpy calls a step) and counted once at the end.

        A walker still going after ``states`` steps has met a state twice, so it goes round a cycle until
        the step cap and never ends: its remaining visits are counted from one lap of the cycle instead of
        being walked (the cliff's 200-step cap is then 96 steps of walking)."""
        count, states = policies.shape
        nxt, ends = self._certain
        position = np.full(count, int(np.flatnonzero(self.start)[0]))
        table = np.arange(count)
        sink = count * states  # where a walker that has ended is counted: a slot past the tables'
        flat = table * states
        walked = min(self.horizon, states) if 2 * states < self.horizon else self.horizon
        trail = np.empty((walked, count), dtype=np.int64)
        steps = 0
        alive = np.ones(count, dtype=bool)
        for steps in range(1, walked + 1):
            np.add(flat, position, out=trail[steps - 1])
            trail[steps - 1][~alive] = sink
            action = policies[table, position]
            alive &= ~ends[position, action]
            position = nxt[position, action]
            if steps % 8 == 0 and not alive.any():
                break
        counts = np.bincount(trail[:steps].ravel(), minlength=sink + 1)[:sink].astype(np.float64)
        left = self.horizon - steps
        if left > 0 and alive.any():  # on their cycles: one more lap of up to `states` steps, counted to the cap
            going = np.flatnonzero(alive)
            lap = np.empty((states, len(going)), dtype=np.int64)
            here = position[going]
            for j in range(states):
                lap[j] = here
                here = nxt[here, policies[going, here]]
            first = lap[0]
            returns = lap[1:] == first  # (states - 1, walkers): back at the lap's first state
            length = np.where(returns.any(axis=0), np.argmax(returns, axis=0) + 1, states)
            j = np.arange(states)[:, None]
            # step `steps + i` (i < left) is at lap[i % length]: lap position j < length is visited this often
            often = np.where(j < np.minimum(length, left)[None, :], (left - 1 - j) // length[None, :] + 1, 0)
            counts += np.bincount((lap + (going * states)[None, :]).ravel(), weights=often.ravel(),
                                  minlength=sink)
        return counts.reshape(count, states)

    def _spread(self, policies: np.ndarray) -> np.ndarray:
        """Expected visits where moves are random: the state distribution pushed a step at a time."""
        count, states = policies.shape
        rows = np.arange(states)[None, :]
        if self.moves_deterministic:  # one outcome each: (N, S) arrays, a third of the work
            nxt, ends = self._certain
            going = (~ends[rows, policies]).astype(np.float64)
            index = (nxt[rows, policies] + (np.arange(count) * states)[:, None]).ravel()
        else:
            going = (self.probability * ~self.terminal)[rows, policies]  # (N, S, K): the mass that steps on
            index = (self.next[rows, policies] + (np.arange(count) * states)[:, None, None]).ravel()
        mass = np.repeat(self.start[None, :], count, axis=0)
        visits = np.zeros((count, states))
        size = count * states
        for step in range(self.horizon):
            visits += mass
            moving = mass * going if going.ndim == 2 else mass[:, :, None] * going
            mass = np.bincount(index, weights=moving.ravel(), minlength=size).reshape(count, states)
            if step % 8 == 7 and not mass.max() > NEGLIGIBLE:
                break
        return visits
