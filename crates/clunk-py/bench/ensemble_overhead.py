"""The ensemble's overhead on the local pool and on a Dask LocalCluster (threads, or
processes), against the engine alone: Latin-hypercube samples of ip_b1mm run to 1 s, each
path timed three times in turn, the least of each kept."""
import json, sys, time
import clunk
from clunk import _native

PARAMS = {"meshes[0].backlash": clunk.Uniform(0.8e-3, 1.2e-3), "loads[0].signal.value": clunk.Uniform(0.40, 0.50)}


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main():
    from dask.distributed import Client, LocalCluster

    model = json.load(open(sys.argv[2] if len(sys.argv) > 2 else "fixtures/ip_b1mm.json"))
    model["solver"]["t_end"] = 1.0
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    values, _ = _native.design(model, [(p, str(d)) for p, d in PARAMS.items()], n, "lhs", 0, [])
    threads = LocalCluster(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
    procs = LocalCluster(processes=True, n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)
    paths = {
        "engine alone": lambda: _native.run_samples(model, list(PARAMS), values),
        "ensemble, local pool": lambda: clunk.ensemble(model, PARAMS, n),
    }
    with Client(threads) as ct, Client(procs) as cp:
        paths["ensemble, dask threads"] = lambda: clunk.ensemble(model, PARAMS, n, executor=ct)
        paths["ensemble, dask processes"] = lambda: clunk.ensemble(model, PARAMS, n, executor=cp)
        best = {k: float("inf") for k in paths}
        for _ in range(3):
            for k, f in paths.items():
                best[k] = min(best[k], timed(f))
    e = best["engine alone"]
    for k, d in best.items():
        print(f"{k}: {d:.2f} s, {d / e:.3f}x", flush=True)


if __name__ == "__main__":
    main()
