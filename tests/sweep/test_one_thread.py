"""A sweep's mission computes on one thread: BLAS and OpenMP pools, OpenCV, Open3D's ray casting."""

import multiprocessing


def _limits_after_one_thread(queue) -> None:
    import cv2
    from threadpoolctl import threadpool_info

    from drivers.sim import render
    from executive.sweep.mission import one_thread

    before = (cv2.getNumThreads(), render._cast_threads)
    one_thread()
    queue.put({"before": before, "pools": [p["num_threads"] for p in threadpool_info()],
               "cv2": cv2.getNumThreads(), "cast": render._cast_threads})


def test_one_thread_limits_every_pool_a_mission_uses():
    ctx = multiprocessing.get_context("spawn")  # a process of its own: the limits stay there
    queue = ctx.Queue()
    process = ctx.Process(target=_limits_after_one_thread, args=(queue,))
    process.start()
    got = queue.get(timeout=120)
    process.join(30)
    assert got["before"][1] == 0  # by default ray casting takes every core
    assert got["pools"] and set(got["pools"]) == {1}  # numpy's, scipy's and OpenCV's OpenBLAS at least
    assert got["cv2"] == 1
    assert got["cast"] == 1
