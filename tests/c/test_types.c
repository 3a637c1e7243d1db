/* Status strings, version and precision query (types.h). */
#include "check.h"

static void test_status_strings(void)
{
    const char *txt[MSV_STATUS_COUNT];
    const char *unknown = msv_status_str(MSV_STATUS_COUNT);
    int i, j;
    CHECK(unknown != NULL);
    for (i = 0; i < (int)MSV_STATUS_COUNT; ++i) {
        txt[i] = msv_status_str((msv_status)i);
        CHECK(txt[i] != NULL);
        if (txt[i] == NULL) {
            continue;
        }
        CHECK(strlen(txt[i]) > 0);
        /* a known code never reads as the unknown-code text */
        CHECK(unknown == NULL || strcmp(txt[i], unknown) != 0);
        for (j = 0; j < i; ++j) {
            CHECK(txt[j] == NULL || strcmp(txt[i], txt[j]) != 0);
        }
    }
    /* every out-of-range code gives the same fixed, non-NULL text */
    CHECK(msv_status_str((msv_status)99) != NULL);
    CHECK(unknown != NULL && msv_status_str((msv_status)99) != NULL &&
          strcmp(msv_status_str((msv_status)99), unknown) == 0);
    CHECK(msv_status_str((msv_status)-1) != NULL);
    CHECK(unknown != NULL && msv_status_str((msv_status)-1) != NULL &&
          strcmp(msv_status_str((msv_status)-1), unknown) == 0);
}

static void test_version_and_precision(void)
{
    char want[32];
    const char *v = msv_version();
    sprintf(want, "%d.%d.%d", MSV_VERSION_MAJOR, MSV_VERSION_MINOR, MSV_VERSION_PATCH);
    CHECK(v != NULL && strcmp(v, want) == 0);
    CHECK(msv_real_is_float() == (sizeof(msv_real) == sizeof(float) ? 1 : 0));
#ifdef MSV_USE_FLOAT
    CHECK(msv_real_is_float() == 1);
#else
    CHECK(msv_real_is_float() == 0);
#endif
    CHECK(MSV_NDOF == 6);
    CHECK(MSV_MAX_THRUSTERS >= 8);
}

int main(void)
{
    test_status_strings();
    test_version_and_precision();
    return check_report("test_types");
}
