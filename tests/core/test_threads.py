"""Items on a few threads: results in order, few computed ahead, none started after a stop."""
import threading
import time

from semantic_registration.core.threads import PerThread, in_order


def test_results_come_in_order_with_few_items_ahead():
    started, taken, ahead = [], [0], []
    lock = threading.Lock()

    def work(i):
        with lock:
            started.append(i)
            ahead.append(len(started) - taken[0])
        time.sleep(0.02 if i % 3 else 0.05)     # later items often finish first
        return i * i

    out = []
    for value in in_order(work, range(12), 2, "test"):
        out.append(value)
        taken[0] += 1
    assert out == [i * i for i in range(12)]
    assert max(ahead) <= 3       # two running and one waiting beyond what was taken


def test_leaving_early_starts_no_further_item():
    started = []

    def work(i):
        started.append(i)
        time.sleep(0.01)
        return i

    for value in in_order(work, range(50), 2, "test"):
        if value == 3:
            break
    time.sleep(0.05)
    assert len(started) <= 7


def test_each_thread_opens_its_own():
    opened = PerThread(lambda: object())
    mine = opened.get()
    theirs = []
    t = threading.Thread(target=lambda: theirs.append(opened.get()))
    t.start()
    t.join()
    assert opened.get() is mine and theirs[0] is not mine
