"""A real Dask cluster for the tests: dask-scheduler and dask-worker processes on 127.0.0.1."""
import os
import signal
import subprocess
import sys
import time

import distributed


class Cluster:
    """dask-scheduler and dask-worker processes on 127.0.0.1 (no nanny: a killed worker stays
    dead, so the other one finishes the batch)."""

    def __init__(self, tmp, workers):
        self.file = os.path.join(tmp, "scheduler.json")
        env = dict(os.environ)  # ctest's PYTHONPATH: the module and aam25d_dask
        self.procs = [subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", self.file],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
        deadline = time.monotonic() + 60
        while not os.path.exists(self.file):
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        for k in range(workers):
            self.procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                 self.file, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host",
                 "127.0.0.1", "--local-directory", os.path.join(tmp, "worker%d" % k)],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))
        self.client = distributed.Client(scheduler_file=self.file, timeout=30)
        self.client.wait_for_workers(workers, timeout=60)

    def kill_worker(self, address):
        """SIGKILLs the worker at `address` (no nanny: it stays dead); returns its pid."""
        pid = self.client.run(os.getpid, workers=[address])[address]
        os.kill(pid, signal.SIGKILL)
        return pid

    def close(self):
        self.client.close()
        for p in self.procs:
            p.kill()
            p.wait()

