/* Defaults of the sanitizer runtimes, linked into every target of a TWIST_SANITIZE or TWIST_FUZZ
 * build, so that a test or tool behaves the same however it is started (ctest, by hand, a
 * GoogleTest death test). ASAN_OPTIONS / LSAN_OPTIONS in the environment still override them.
 *  - malloc returns NULL on an absurd size, as a real malloc does: libhdf5 asks for sizes read
 *    from a corrupt file and reports the failure as an error;
 *  - LeakSanitizer skips the leak libhdf5 1.10.8 has on some corrupt files (tests/lsan.supp). */
const char* __asan_default_options(void) { return "allocator_may_return_null=1"; }
const char* __lsan_default_options(void) { return "suppressions=" TWIST_LSAN_SUPPRESSIONS; }
