"""The inverse section's prose reads its influx numbers from the result (issue 13 item 4): the
sentence changes with the numbers, and says above or below by the sign."""

from analysis.report.inverse import _versus


def test_versus_reads_the_check():
    q_exit = 4.97e-4
    assert _versus({"q1_m3_s": 5.37e-4}, q_exit) == "8.0 % above"
    assert _versus({"q1_m3_s": 3.69e-4}, q_exit) == "25.8 % below"
    assert _versus({"q1_m3_s": 3.70e-4}, q_exit) != _versus({"q1_m3_s": 3.69e-4}, q_exit)
