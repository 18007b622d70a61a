//! The CPU time a step cost, the upstream programs it ran included (bench, annual, cluster
//! stamps all report it).

/// CPU seconds (user + system) of this process and of its children that have been waited
/// for (`getrusage` RUSAGE_SELF + RUSAGE_CHILDREN). Children count once they have exited,
/// grandchildren once their parent waited for them, so a step's delta covers the upstream
/// programs it ran (mkillum's rtrace and rcontrib included).
pub fn cpu_seconds() -> f64 {
    fn get(who: libc::c_int) -> f64 {
        // SAFETY: getrusage writes into the struct we pass and reads nothing else.
        let mut u: libc::rusage = unsafe { std::mem::zeroed() };
        let r = unsafe { libc::getrusage(who, &mut u) };
        if r != 0 {
            return 0.0;
        }
        let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        tv(u.ru_utime) + tv(u.ru_stime)
    }
    get(libc::RUSAGE_SELF) + get(libc::RUSAGE_CHILDREN)
}
