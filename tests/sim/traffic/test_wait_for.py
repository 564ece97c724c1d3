"""The wait-for graph: chains for the console's "why", cycles for deadlocks."""

from __future__ import annotations

from sim.traffic.wait_for import chain, cycles


def test_chain_follows_who_waits_for_whom():
    assert chain({"a": "b", "b": "c"}, "a") == ["a", "b", "c"]
    assert chain({}, "a") == ["a"]


def test_a_two_robot_and_a_three_robot_cycle_are_found_once_each():
    graph = {"a": "b", "b": "a", "x": "y", "y": "z", "z": "x", "p": "x"}
    assert sorted(cycles(graph)) == [["a", "b"], ["x", "y", "z"]]


def test_chains_without_a_cycle_have_none():
    assert cycles({"a": "b", "b": "c", "d": "c"}) == []
