"""The robot process (§3.2): preprocessing, the loop that runs a controller on each perception."""
